"""The swing-up controller as an object that hardware calls once per control period.

:class:`RealtimeController` wraps the compiled supervisor of Sec. V (the very kernel that
:func:`dipc.simulate` runs, :func:`dipc._control_core.supervisor_step`) behind a call that does
no allocation and no validation work per sample: everything the kernel reads — parameters,
configuration, LQR gain and cost matrices and the controller's memory — lives in one
preallocated float array, and a call passes only that array, the time and the measurement.

::

    import numpy as np, dipc
    from dipc.realtime import RealtimeController
    rt = RealtimeController(dipc.PAPER, control_rate=1000.0)
    rt.warm_up()                        # compile / load the kernel before the loop starts
    y = np.array(dipc.PAPER_START)      # the measurement buffer, refreshed in place each period
    u1, u2, mode = rt.step(y)           # the time advances by 1/rate per call

``step`` takes a float64 array of 6 (the fast path) or a tuple of 6 floats; anything else (5 or
7 numbers, strings, a 2-D array) raises :class:`dipc.StateError` and advances nothing. A
measurement with a non-finite entry or one outside :data:`MEASUREMENT_LIMITS` (|x| ≤ 100 m,
|ẋ| ≤ 100 m/s, |θ1|, |θ2| ≤ 1e6 rad unwrapped, |θ̇1|, |θ̇2| ≤ 1000 rad/s: beyond any real
DIPC, so a sensor fault), and any sample whose computed command is not finite, gives
``(0.0, 0.0, FAULT)`` and leaves the controller's memory unchanged: a hardware loop never gets
a command computed from garbage.
"""

from __future__ import annotations

import math

import numpy as np

from . import _control_core as cc
from ._jit import njit
from ._physics import FAST
from .control import SupervisorView, SwingUpConfig, SwingUpController
from .errors import StateError, field_error
from .params import PARAM_FIELDS, Params

#: mode code returned for a measurement that is not finite or not plausible, or a command that is
#: not finite (the inputs are then zero and the memory unchanged)
FAULT = -2

#: largest plausible |value| of each measurement (x [m], ẋ [m/s], θ1 [rad], θ̇1 [rad/s], θ2 [rad],
#: θ̇2 [rad/s]); beyond them the measurement is a sensor fault (the angles are unwrapped, so
#: their bound allows many turns)
MEASUREMENT_LIMITS = (100.0, 100.0, 1e6, 1000.0, 1e6, 1000.0)

_NP = len(PARAM_FIELDS)
# layout of the workspace array: parameters, configuration, K (2×6), P (6×6), memory,
# measurement limits, a copy of the memory (restored when a command is not finite)
_O_P = 0
_O_CFG = _O_P + _NP
_O_K = _O_CFG + cc.N_CFG
_O_PP = _O_K + 12
_O_CS = _O_PP + 36
_O_LIM = _O_CS + cc.N_STATE
_O_BK = _O_LIM + 6
_N_WS = _O_BK + cc.N_STATE


@njit(**FAST)
def _rt_step(ws, t, y):
    """One sample: the supervisor on the measurement ``y`` at time ``t`` → (u1, u2, mode)."""
    for j in range(6):
        if not abs(y[j]) <= ws[_O_LIM + j]:  # also catches NaN
            return 0.0, 0.0, FAULT
    p = ws[_O_P:_O_CFG]
    cfg = ws[_O_CFG:_O_K]
    K = ws[_O_K:_O_PP].reshape((2, 6))
    P = ws[_O_PP:_O_CS].reshape((6, 6))
    cs = ws[_O_CS:_O_LIM]
    ws[_O_BK:_N_WS] = cs
    u1, u2 = cc.supervisor_step(p, cfg, K, P, cs, t, y[0], y[1], y[2], y[3], y[4], y[5])
    if not (math.isfinite(u1) and math.isfinite(u2)):
        cs[:] = ws[_O_BK:_N_WS]
        return 0.0, 0.0, FAULT
    return u1, u2, int(cs[cc.S_MODE])


@njit(**FAST)
def _rt_reset(ws):
    cc.reset_memory(ws[_O_CFG:_O_K], ws[_O_CS:_O_LIM])


class RealtimeController(SupervisorView):
    """The swing-up and balance supervisor for a real-time loop (one call per control period).

    ``params`` is the model the controller believes, ``config`` a
    :class:`~dipc.control.SwingUpConfig` (its ``u1_max``/``u2_max`` are the actuator limits the
    controller respects), ``control_rate`` in Hz. :meth:`step` advances the time by
    ``1/control_rate`` per call (the first call is at t = 0); :meth:`step_at` takes the time
    explicitly. Both return ``(u1 [N], u2 [N·m], mode_code)`` with ``mode_code`` an index into
    :data:`mode_names` (or :data:`FAULT`). The outputs equal those of
    :class:`~dipc.control.SwingUpController` called with the same arguments: the same kernel.
    """

    def __init__(self, params: Params, config: SwingUpConfig | None = None,
                 control_rate: float = 1000.0, measurement_limits=MEASUREMENT_LIMITS):
        lim = np.array(measurement_limits, dtype=object).ravel()
        if lim.shape != (6,) or not all(
                isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool)
                and v > 0 for v in lim):
            raise field_error(StateError, "measurement_limits", measurement_limits,
                              "6 numbers > 0 (inf for none): |x|, |ẋ|, |θ1|, |θ̇1|, |θ2|, |θ̇2|")
        ctrl = SwingUpController(params, config, control_rate=control_rate)
        self.params = params
        self.config = ctrl.config
        self.control_rate = ctrl.control_rate
        self.dt = 1.0 / self.control_rate
        ws = np.zeros(_N_WS)
        ws[_O_P:_O_CFG] = ctrl._p
        ws[_O_CFG:_O_K] = ctrl.cfg
        ws[_O_K:_O_PP] = ctrl.K.ravel()
        ws[_O_PP:_O_CS] = ctrl.P.ravel()
        ws[_O_LIM:_O_BK] = lim.astype(np.float64)
        self._ws = ws
        #: the plausible range of each measurement (see :data:`MEASUREMENT_LIMITS`)
        self.measurement_limits = tuple(float(v) for v in lim)
        #: the controller's whole memory (a view into the workspace; layout ``_control_core.S_*``)
        self.memory = ws[_O_CS:_O_LIM]
        self.K = ctrl.K.copy()
        self.P = ctrl.P.copy()
        self._k = 0
        self._step = _rt_step
        self.reset()

    def reset(self) -> None:
        """Forget everything: the next call starts from mode selection at t = 0."""
        _rt_reset(self._ws)
        self._k = 0

    def step(self, measured_state) -> tuple[float, float, int]:
        """The inputs for this control period; the time advances by 1/control_rate per call."""
        # the kernel reads six entries unchecked: the length is checked here (a try costs
        # nothing when nothing is raised; a wrong type fails to compile in numba)
        try:
            if len(measured_state) == 6:
                out = self._step(self._ws, self._k * self.dt, measured_state)
                self._k += 1
                return out
        except Exception:  # noqa: BLE001 - any failure here means a malformed measurement
            pass
        raise _bad_measurement(measured_state)

    def step_at(self, t: float, measured_state) -> tuple[float, float, int]:
        """The inputs for the measurement taken at time ``t`` [s] (from the start of the run)."""
        if isinstance(t, bool) or not isinstance(t, (int, float, np.floating, np.integer)) \
                or not 0.0 <= t < math.inf:
            raise field_error(StateError, "t", t, "a finite time ≥ 0 s (from the start of the run)")
        try:
            if len(measured_state) == 6:
                return self._step(self._ws, float(t), measured_state)
        except Exception:  # noqa: BLE001 - any failure here means a malformed measurement
            pass
        raise _bad_measurement(measured_state)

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
        try:
            s = np.ascontiguousarray(measured_state, dtype=np.float64)
        except (TypeError, ValueError):
            raise _bad_measurement(measured_state) from None
        if s.shape != (6,):
            raise _bad_measurement(measured_state)
        return s

    @property
    def time(self) -> float:
        """Time [s] of the next :meth:`step`."""
        return self._k * self.dt

    def __repr__(self) -> str:
        return (f"RealtimeController({self.control_rate:g} Hz, mode={self.mode!r}, "
                f"t_next={self.time:.6g} s)")


def _bad_measurement(measured_state) -> StateError:
    shown = measured_state
    if isinstance(shown, np.ndarray):
        shown = shown.tolist() if shown.size <= 12 else f"an array of shape {shown.shape}"
    return field_error(StateError, "measured_state", shown,
                       "6 numbers (x, ẋ, θ1, θ̇1, θ2, θ̇2): a float64 array of shape (6,) or a tuple of 6 floats")


__all__ = ["RealtimeController", "FAULT", "MEASUREMENT_LIMITS"]
