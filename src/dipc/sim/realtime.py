"""The swing-up controller as an object that hardware calls once per control period.

:class:`RealtimeController` wraps the compiled supervisor of Sec. V (the very kernel that
:func:`dipc.simulate` runs, :func:`dipc._control_core.supervisor`) behind a call that does
no allocation and no validation work per sample: the controller's packed configuration and its
memory are preallocated arrays, and a call passes them, the time and the measurement to the
real-time step rendered for it (``dipc/loop/_rt_template.py``). :class:`Realtime` does the same
for any compiled controller on any plant.

::

    import numpy as np, dipc
    from dipc.sim.realtime import RealtimeController
    rt = RealtimeController(dipc.PAPER, control_rate=1000.0)
    rt.warm_up()                        # compile / load the kernel before the loop starts
    y = np.array(dipc.PAPER_START)      # the measurement buffer, refreshed in place each period
    u1, u2, mode = rt.step(y)           # the time advances by 1/rate per call

``step`` takes a float64 array of 6 (the fast path) or a tuple of 6 floats; anything else (5 or
7 numbers, strings, a 2-D array) raises :class:`dipc.StateError` and advances nothing. A
measurement with a non-finite entry or one outside :data:`MEASUREMENT_LIMITS` (beyond any real
DIPC, so a sensor fault), and any sample whose computed command is not finite, gives
``(0.0, 0.0, FAULT)`` and leaves the controller's memory unchanged: a hardware loop never gets
a command computed from garbage.
"""

from __future__ import annotations

import math

import numpy as np
from numba import types

from .. import loop
from ..control import SupervisorView, SwingUpConfig, SwingUpController
from ..core.plant import Plant
from ..core.registry import plant as registered
from ..errors import StateError, field_error
from ..params import Params
from .rig import Rig, memory_size

#: mode code returned for a measurement that is not finite or not plausible, or a command that is
#: not finite (the inputs are then zero and the memory unchanged)
FAULT = -2

#: largest plausible |value| of each measurement (x [m], ẋ [m/s], θ1 [rad], θ̇1 [rad/s], θ2 [rad],
#: θ̇2 [rad/s]); beyond them the measurement is a sensor fault (the angles are unwrapped, so
#: their bound allows many turns)
MEASUREMENT_LIMITS = (100.0, 100.0, 1e6, 1000.0, 1e6, 1000.0)

#: the default plausible rate of a coordinate behind a rig (an angle [rad/s], a position [m/s]):
#: a measured position that moved further from the last accepted one than this rate allows
#: over the time between them (plus two encoder steps), or an estimated rate beyond it, is a
#: FAULT. Ten times the fastest rate of the paper's swing-up (θ̇2 ≈ 10 rad/s) and 27 times its
#: cart's (0.37 m/s); at 1 kHz a position may move 0.1 rad or 0.01 m per sample
PLAUSIBLE_RATES = {"angle": 100.0, "position": 10.0}

#: the longest time [s] between two steps of one run: a later one (or an earlier one) is
#: refused, as a clock in the wrong unit or a loop that stalled (``reset()`` starts a new run)
MAX_TIME_GAP = 1.0

class Realtime:
    """Any compiled controller for a real-time loop on any plant (one call per control period).

    ``controller`` has ``compiled()`` (:class:`~dipc.core.controller.CompiledController`: its
    own step, the one the closed loop calls); ``plant`` is a registry name or a Plant (default:
    the DIPC); ``measurement_limits`` the largest plausible |value| of each state entry
    (default: none beyond finiteness). :meth:`step_at` returns ``(u1, …, mode code)``, FAULT
    as the module's text says.

    With ``rig`` (a :class:`dipc.rig.Rig`: its ``estimator``, ``velocity_filter``,
    ``observer_accel_std``, ``predict`` and ``compute_delay`` are read), a measurement is the
    encoders' positions, one per coordinate (the DIPC's x, θ1, θ2), and the state the controller
    sees is the estimate the closed loop makes (the same compiled estimator), over the
    measurement ``delay`` [samples] and the computation delay, at ``control_rate`` [Hz]
    (default: the controller's), on the model ``model`` (default: the controller's
    ``params``, else the plant's). :attr:`estimate` is the last estimate. ``rate_limits``
    is each coordinate's plausible |rate| [m/s or rad/s] (default :data:`PLAUSIBLE_RATES` by
    kind, whose rule makes a sample FAULT, as does an estimate that is not finite), the
    estimator's memory restored as well (the sample was never taken), so one encoder glitch
    costs one sample.

    The time ``t`` of a step may not go back, nor move on by more than :data:`MAX_TIME_GAP`
    (a :class:`dipc.StateError`); :meth:`reset` starts a new run at any time.
    """

    def __init__(self, controller, plant="dipc", measurement_limits=None, rig=None, delay=0,
                 control_rate=None, model=None, rate_limits=None):
        if not (isinstance(plant, str) or isinstance(plant, Plant)):
            raise field_error(StateError, "plant", type(plant).__name__, "a plant name (dipc.plants()) or a Plant")
        self.plant = registered(plant) if isinstance(plant, str) else plant
        self.controller = controller
        kernels = controller.compiled() if callable(getattr(controller, "compiled", None)) else None
        if kernels is None:
            raise field_error(StateError, "controller", type(controller).__name__,
                              "a controller with a compiled form (compiled() is None)")
        n = self.plant.n_state
        lim = (math.inf,) * n if measurement_limits is None else measurement_limits
        arr = _positive_numbers("measurement_limits", lim, n, "one per state entry")
        self.measurement_limits = tuple(float(v) for v in arr)
        mod = loop.realtime_module(self.plant.kernels, kernels)
        nc, nm, m = kernels.config.shape[0], kernels.memory_size, self.plant.n_input
        head = np.zeros(mod.N_HEAD)
        head[[mod.H_CFG, mod.H_MEM, mod.H_MODE]] = nc, nm, kernels.mode_slot
        # the workspace in the layout rt_step and rt_step_rig document (loop/_rt_template.py)
        parts = [head, kernels.config, kernels.memory, np.zeros(nm), arr, np.zeros(m)]
        rig_block = self._rig_block(rig, delay, control_rate, model, controller)
        self.rig = rig
        if rig_block is not None:
            rc, em, pe = rig_block
            head[[mod.H_RC, mod.H_EM, mod.H_PE]] = rc.shape[0], em.shape[0], pe.shape[0]
            guard = self._guard(rig, rate_limits)
            at_estimate = sum(p.shape[0] for p in parts) + rc.shape[0] + em.shape[0] + pe.shape[0] + n
            parts += [rc, em, pe, np.zeros(n), np.zeros(n), np.zeros(m), guard, np.zeros(em.size)]
            #: each coordinate's plausible |rate| (see :data:`PLAUSIBLE_RATES`)
            self.rate_limits = tuple(float(v) for v in guard[:n // 2])
        self._ws = ws = np.concatenate(parts)
        #: the estimate the last step made (a view into the workspace; None without a rig)
        self.estimate = None if rig_block is None else ws[at_estimate:at_estimate + n]
        #: the controller's whole memory (a view into the workspace)
        self.memory = ws[mod.N_HEAD + nc:mod.N_HEAD + nc + nm]
        step = mod.rt_step if rig_block is None else mod.rt_step_rig
        _seal(step)
        self._rt_step, self._rt_reset = step, mod.rt_reset
        self._n = n if rig_block is None else n // 2

    def _rig_block(self, rig, delay, control_rate, model, controller):
        """(rig configuration, estimator memory, model parameters) of a rig, or None."""
        if rig is None:
            return None
        if not isinstance(rig, Rig):
            raise field_error(StateError, "rig", type(rig).__name__, "a dipc.rig.Rig or None")
        if isinstance(delay, bool) or not isinstance(delay, (int, np.integer)) or delay < 0:
            raise field_error(StateError, "delay", delay, "an integer ≥ 0 (control samples)")
        rate = control_rate if control_rate is not None else getattr(controller, "control_rate", None)
        if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not 0 < rate < math.inf:
            raise field_error(StateError, "control_rate", rate, "a finite number of Hz > 0")
        rig.check_for(self.plant)
        if rig.estimator == "exact":
            raise field_error(StateError, "rig.estimator", rig.estimator, "'difference' or 'observer' "
                              "(the real-time step behind a rig takes the encoders' positions)")
        if model is None:
            model = getattr(controller, "params", None)
            model = model if hasattr(model, "as_array") and len(model.as_array()) == len(
                self.plant.param_fields) else self.plant.params
        rc = rig.config(self.plant, 1.0 / float(rate), 1, int(delay))
        em = np.zeros(memory_size(self.plant.n_state, self.plant.n_input, int(delay), rig.compute_delay))
        return rc, em, np.asarray(model.as_array(), dtype=float)

    def _guard(self, rig, rate_limits) -> np.ndarray:
        """The glitch guard's block: each coordinate's plausible rate and slack (two encoder
        steps), then room for the last accepted positions and their time."""
        nq = self.plant.n_state // 2
        if rate_limits is None:
            rate_limits = [PLAUSIBLE_RATES["angle" if a else "position"]
                           for a in self.plant.state.angles[0::2]]
        arr = _positive_numbers("rate_limits", rate_limits, nq, "[m/s or rad/s], one per coordinate")
        return np.concatenate([arr, 2.0 * rig.resolutions(self.plant), np.zeros(nq + 1)])

    def reset(self) -> None:
        self._rt_reset(self._ws)
        self._t_last = None

    _t_last = None

    def step_at(self, t: float, measured_state):
        """(u1, …, mode code) for the measurement taken at time ``t`` [s]."""
        t = _checked_time(self._t_last, t)
        out = _sample(self._rt_step, self._ws, t, measured_state, self._n, self._checked)
        self._t_last = t
        return out

    def _checked(self, measured_state) -> np.ndarray:
        """``measured_state`` as a float64 array of the n numbers a step takes (the plant's
        state, or its positions behind a rig's estimator), or a one-line error."""
        s = _as_measurement(measured_state)
        if s is None or s.shape != (self._n,):
            what = (self.plant._names() if self._n == self.plant.n_state
                    else "(" + ", ".join(self.plant.state.names[0::2]) + "), the encoders' positions")
            raise field_error(StateError, "measured_state", measured_state, f"{self._n} numbers {what}")
        return s


class RealtimeController(SupervisorView, Realtime):
    """The swing-up and balance supervisor for a real-time loop (one call per control period).

    ``params`` is the model the controller believes, ``config`` a
    :class:`~dipc.control.SwingUpConfig` (its ``u1_max``/``u2_max`` are the actuator limits the
    controller respects), ``control_rate`` in Hz. :meth:`step` advances the time by
    ``1/control_rate`` per call (the first call is at t = 0); :meth:`step_at` takes the time
    explicitly (not before the last step's, nor more than :data:`MAX_TIME_GAP` after it). Both
    return ``(u1 [N], u2 [N·m], mode_code)`` with ``mode_code`` an index into
    :data:`mode_names` (or :data:`FAULT`). The outputs equal those of
    :class:`~dipc.control.SwingUpController` called with the same arguments: the same kernel,
    as :class:`Realtime` (the real-time face of every compiled controller) runs it. The
    controller's whole memory (layout ``_control_core.S_*``) is :attr:`memory`.
    """

    def __init__(self, params: Params, config: SwingUpConfig | None = None,
                 control_rate: float = 1000.0, measurement_limits=MEASUREMENT_LIMITS):
        ctrl = SwingUpController(params, config, control_rate=control_rate)
        Realtime.__init__(self, ctrl, "dipc", measurement_limits)
        self.params = params
        self.config = ctrl.config
        self.control_rate = ctrl.control_rate
        self.dt = 1.0 / self.control_rate
        self.K = ctrl.K.copy()
        self.P = ctrl.P.copy()
        self._step = self._rt_step
        self.reset()

    def reset(self) -> None:
        """Forget everything: the next call starts from mode selection at t = 0."""
        Realtime.reset(self)
        self._k = 0

    def step(self, measured_state) -> tuple[float, float, int]:
        """The inputs for this control period; the time advances by 1/control_rate per call."""
        t = self._k * self.dt
        if self._t_last is not None and t < self._t_last:   # after a later step_at: refused
            self.check_state(measured_state)
            _checked_time(self._t_last, t)
        out = _sample(self._step, self._ws, t, measured_state, 6, self.check_state)
        self._k += 1
        self._t_last = t
        return out

    def warm_up(self) -> None:
        """Compile (or load from numba's cache) the per-sample kernel now, not at the first sample,
        for the array and the tuple forms of the measurement; the memory is reset afterwards."""
        y = np.array([0.0, 0.0, 0.5 * math.pi, 0.0, 0.0, 0.0])
        self.step_at(0.0, y)
        self.step_at(0.0, (0.0, 0.0, 0.5 * math.pi, 0.0, 0.0, 0.0))
        self.reset()

    @staticmethod
    def check_state(measured_state) -> np.ndarray:
        """A measurement as the float64 array of 6 that :meth:`step` takes fastest (validated)."""
        s = _as_measurement(measured_state)
        if s is None or s.shape != (6,):
            shown = measured_state
            if isinstance(shown, np.ndarray):
                shown = shown.tolist() if shown.size <= 12 else f"an array of shape {shown.shape}"
            raise field_error(StateError, "measured_state", shown, "6 numbers (x, ẋ, θ1, θ̇1, θ2, "
                              "θ̇2): a float64 array of shape (6,) or a tuple of 6 floats")
        return s

    _checked = check_state   # what Realtime.step_at checks a measurement with

    @property
    def time(self) -> float:
        """Time [s] of the next :meth:`step`."""
        return self._k * self.dt

    def __repr__(self) -> str:
        return (f"RealtimeController({self.control_rate:g} Hz, mode={self.mode!r}, "
                f"t_next={self.time:.6g} s)")


#: the per-sample kernels compiled for an array measurement and closed to other forms, and (as
#: ``(id, "tuple")``) those compiled for a tuple of floats too
_SEALED: set = set()


def _seal(step) -> None:
    """Compile ``step`` (``rt_step(ws, t, y)``) for a float64 array ``y`` and close it
    to any other form: numba would otherwise try to compile it for whatever a caller passes (a
    6×6 array, a list of strings) and fail after minutes, in the middle of a real-time loop. The
    tuple form is compiled only when a tuple arrives (:func:`_admit_tuple`): a cold compile of
    each form costs as much as the other. Loads from numba's cache when it can; once per kernel
    and process."""
    if id(step) not in _SEALED:
        _compile_only(step, id(step), None)


def _sample(step, ws, t: float, y, n: int, check):
    """One sample of a sealed kernel: ``step(ws, t, y)``. The kernel reads n entries unchecked,
    so the length is checked here (a try costs nothing when nothing is raised); it takes a
    float64 array of n or a tuple of n floats and compiles nothing else (:func:`_seal`): any
    other form is converted once by ``check(y)`` (a list, a strided array) or refused in one
    line."""
    try:
        if len(y) == n:
            return step(ws, t, y)
    except Exception:  # noqa: BLE001 - not a form the kernel takes: converted or refused below
        _admit_tuple(step, n, y)
    return step(ws, t, check(y))


def _admit_tuple(step, n: int, y) -> None:
    """At the first tuple of ``n`` floats a sealed ``step`` is given, compile its tuple form
    (that sample is converted to an array; the next tuples go to the kernel as they are). No
    other form is ever compiled."""
    key = (id(step), "tuple")
    if (key in _SEALED or id(step) not in _SEALED or type(y) is not tuple or len(y) != n
            or not all(isinstance(v, float) for v in y)):
        return
    _compile_only(step, key, n)


def _compile_only(step, key, n: int | None) -> None:
    """Compile ``step`` for a float64 array ``y`` (``n`` None) or a tuple of ``n`` floats, then
    close it to any other form again; ``key`` joins :data:`_SEALED`."""
    arr = types.Array(types.float64, 1, "C")
    step.disable_compile(False)
    try:
        step.compile((arr, types.float64, arr if n is None else types.UniTuple(types.float64, n)))
    finally:
        step.disable_compile()
    _SEALED.add(key)


def _positive_numbers(field: str, value, n: int, what: str) -> np.ndarray:
    """``value`` as a float array of ``n`` numbers > 0 (inf allowed), or one line."""
    arr = np.array(value, dtype=object).ravel()
    if arr.shape != (n,) or not all(
            isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool)
            and v > 0 for v in arr):
        raise field_error(StateError, field, value, f"{n} numbers > 0 (inf for none), {what}")
    return arr.astype(np.float64)


def _as_measurement(measured_state) -> np.ndarray | None:
    """``measured_state`` as a float64 array if it is real numbers, else None: not complex
    numbers (numpy would drop the imaginary part), booleans or strings (numpy would read
    True as 1.0 and "1.5" as 1.5)."""
    if isinstance(measured_state, (list, tuple)) and any(
            isinstance(v, (bool, np.bool_, str, bytes)) for v in measured_state):
        return None
    try:
        a = np.asarray(measured_state)
        if a.dtype.kind not in "fiu":
            return None
        return np.ascontiguousarray(a, dtype=np.float64)
    except (TypeError, ValueError):
        return None


def _checked_time(last, t) -> float:
    """``t`` as a float: a finite time ≥ 0 s, not before the last step's ``last`` nor more than
    :data:`MAX_TIME_GAP` after it."""
    if isinstance(t, bool) or not isinstance(t, (int, float, np.floating, np.integer)) \
            or not 0.0 <= t < math.inf:
        raise field_error(StateError, "t", t, "a finite time ≥ 0 s (from the start of the run)")
    t = float(t)
    if last is not None and not last <= t <= last + MAX_TIME_GAP:
        raise field_error(StateError, "t", t, f"in [{last:.9g}, {last + MAX_TIME_GAP:.9g}] s: not "
                          f"before the last step's time {last:.9g} s nor more than MAX_TIME_GAP = "
                          f"{MAX_TIME_GAP:g} s after it (reset() starts a new run)")
    return t


__all__ = ["RealtimeController", "Realtime", "FAULT", "MEASUREMENT_LIMITS", "PLAUSIBLE_RATES", "MAX_TIME_GAP"]
