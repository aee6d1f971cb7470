"""Runs of any registered plant with any compiled controller, on the one closed loop.

:func:`simulate_plant` records one run as a :class:`~dipc.Trajectory` (the plant's state and
input order, its name and state names in the record's metadata); :func:`simulate_many_plant`
runs a batch in parallel. Both take the controller by registry name (built here for the run's
model and control rate, from the settings its registration declares) or as an object with
``compiled()``. The DIPC with the paper's controller keeps its own faces, :func:`dipc.simulate`
and :func:`dipc.simulate_many`, which add that pair's events and metrics; both come here for
any other pair. :class:`RunSettings` are the simulator settings every plant has.
"""

from __future__ import annotations

import importlib
import math
import numbers
from dataclasses import dataclass, fields

import numba
import numpy as np

from .. import loop
from .._util.threads import call_threaded, check_threads
from ..core.controller import common_kernels
from ..core.registry import check_pair, controller_settings
from ..core.registry import controller as make_controller
from ..core.registry import plant as registered_plant
from ..core.settings import build, describe, filled
from ..errors import ConfigError, DipcError, StateError, field_error, prefixed
from .checks import (
    LIMITS,
    _auto_substeps,
    _check_pushes,
    _kick_rows,
    check_duration,
    check_run_size,
    disturbance_rows,
    draw_noise_std,
    push_rows,
)
from .python_engine import run as run_python
from .rig import Rig, draw_model_error
from .trajectory import Event, Trajectory

importlib.import_module("..controllers", __package__)   # the registry's built-in controllers


@dataclass(frozen=True)
class RunSettings:
    """How a run of any plant is simulated: ``control_rate`` [Hz], ``substeps`` RK4 steps per
    sample (default: steps of at most 1 ms), ``u_max`` one limit per input (None: none),
    ``rail`` [m] (plants with a cart), ``joint_limits`` {"joint1": (lo, hi)} [rad] on the
    plant's limited joints, ``noise_std`` one σ per state entry (None: no noise), ``delay``
    [samples], ``record_every`` [samples], ``rig`` a :class:`dipc.rig.Rig` (or a dict of its
    fields; None: the ideal loop). :meth:`for_plant` checks the sizes against a plant."""

    control_rate: float = 1000.0
    substeps: int | None = None
    u_max: tuple | None = None
    rail: float = math.inf
    joint_limits: tuple = ()
    noise_std: tuple | None = None
    delay: int = 0
    record_every: int = 1
    rig: object = None

    def __post_init__(self) -> None:
        rig = Rig(**self.rig) if isinstance(self.rig, dict) else self.rig
        if rig is not None and not isinstance(rig, Rig):
            raise field_error(ConfigError, "rig", type(rig).__name__, "a dipc.rig.Rig, a dict of its fields or None")
        object.__setattr__(self, "rig", None if rig is None or rig.is_ideal else rig)
        r = self.control_rate
        if isinstance(r, bool) or not isinstance(r, numbers.Real) or not (math.isfinite(r) and r > 0):
            raise field_error(ConfigError, "control_rate", r, "a finite number of Hz > 0")
        object.__setattr__(self, "control_rate", float(r))
        if self.substeps is None:
            object.__setattr__(self, "substeps", _auto_substeps(self.control_rate))
        for name, lo in (("substeps", 1), ("record_every", 1), ("delay", 0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < lo:
                raise field_error(ConfigError, name, v, f"an integer ≥ {lo}")
            object.__setattr__(self, name, int(v))
        rail = self.rail
        if isinstance(rail, bool) or not isinstance(rail, numbers.Real) or not rail > 0:
            raise field_error(ConfigError, "rail", rail, "a number > 0 (inf for none) [m]")
        object.__setattr__(self, "rail", float(rail))
        # "no limit" and "no noise" have one form (None), however they were written
        if self.u_max is not None:
            u = _positive_tuple("u_max", self.u_max)
            object.__setattr__(self, "u_max", None if all(math.isinf(v) for v in u) else u)
        if self.noise_std is not None:
            ns = _noise_tuple(self.noise_std)
            object.__setattr__(self, "noise_std", ns if any(v > 0 for v in ns) else None)
        lim = {k: limits_pair(f"joint_limits.{k}", v) for k, v in dict(self.joint_limits).items()}
        object.__setattr__(self, "joint_limits", tuple(sorted(lim.items())))

    @property
    def dt(self) -> float:
        return 1.0 / self.control_rate

    def for_plant(self, plant) -> RunSettings:
        """Checked against ``plant``: one input limit per input, one σ per state entry, a rail
        only on a plant with one and joint limits only on its limited joints."""
        m, n = plant.n_input, plant.n_state
        if self.u_max is not None and len(self.u_max) not in (1, m):
            raise field_error(ConfigError, "u_max", list(self.u_max),
                              f"{m} limits, one per input ({', '.join(plant.inputs.names)})")
        if self.noise_std is not None and len(self.noise_std) not in (1, n):
            raise field_error(ConfigError, "noise_std", list(self.noise_std),
                              f"{n} numbers ≥ 0, one per state entry, or one for all")
        if math.isfinite(self.rail) and "rail" not in plant.limits:
            raise field_error(ConfigError, "rail", self.rail, f"inf: the {plant.name} has no cart")
        for k, _ in self.joint_limits:
            if k not in plant.limits or k == "rail":
                allowed = sorted(j for j in plant.limits if j != "rail")
                raise field_error(ConfigError, f"joint_limits.{k}", k,
                                  "one of " + (", ".join(allowed) or "none on this plant"))
        if self.rig is not None:
            self.rig.check_for(plant)
        return self

    def rig_arrays(self, plant, model, simulated, n_steps: int, rng):
        """(rig configuration, estimator model, actuators' noise, simulated plant) of a run,
        the model error and the noise drawn from ``rng``; (None, None, None, simulated) without
        a rig."""
        rig = self.rig
        if rig is None:
            return None, None, None, simulated
        std = rig.input_noise(plant)
        if (rig.model_error > 0 or np.any(std > 0)) and not isinstance(rng, np.random.Generator):
            raise field_error(ConfigError, "rng", rng, "a numpy.random.Generator when the rig draws "
                              "(model_error or input_noise_std > 0)")
        if rig.model_error > 0:
            if simulated is not model and simulated != model:
                raise field_error(ConfigError, "rig.model_error", rig.model_error,
                                  "0 when the simulated plant is given (the error is drawn about the model)")
            simulated = draw_model_error(model, rig.model_error, rng)
        un = rng.standard_normal((n_steps + 1, plant.n_input)) * std if np.any(std > 0) else None
        return (rig.config(plant, self.dt, self.substeps, self.delay, self.noise_array(plant)),
                model.as_array(), un, simulated)

    def u_max_array(self, plant) -> np.ndarray:
        u = np.inf if self.u_max is None else np.asarray(self.u_max, dtype=float)
        return np.broadcast_to(u, (plant.n_input,)).astype(float)

    def noise_array(self, plant) -> np.ndarray:
        s = 0.0 if self.noise_std is None else np.asarray(self.noise_std, dtype=float)
        return np.broadcast_to(s, (plant.n_state,)).astype(float)

    def box(self, plant):
        return plant.box(self.rail, dict(self.joint_limits))

    def as_dict(self) -> dict:
        d = {f.name: list(v) if isinstance(v := getattr(self, f.name), tuple) else v
             for f in fields(self) if f.name != "rig"}
        d["joint_limits"] = {k: list(v) for k, v in self.joint_limits}
        return d if self.rig is None else {**d, "rig": self.rig.as_dict()}


def _positive_tuple(name, v, one: bool = False) -> tuple:
    """Input limits (one number, or one per input unless ``one``) as floats > 0; ``name`` the
    field the user wrote (``u_max``, or the DIPC's ``u1_max``)."""
    vals = v if isinstance(v, (list, tuple, np.ndarray)) else [v]
    if one and vals is v:
        raise field_error(ConfigError, name, v, "a number > 0 (inf for none)")
    if any(isinstance(x, bool) or not isinstance(x, numbers.Real) or math.isnan(x) or not x > 0
           for x in vals):
        raise field_error(ConfigError, name, list(vals) if len(vals) > 1 else vals[0],
                          "numbers > 0 (inf for none), one per input" if len(vals) > 1
                          else "a number > 0 (inf for none)")
    return tuple(float(x) for x in vals)


def _noise_tuple(v, rule: str = "finite numbers ≥ 0, one per state entry (or one for all)",
                 count: int | None = None) -> tuple:
    """Noise σ (one number, or one per state entry; exactly ``count`` if given) as floats ≥ 0."""
    vals = v if isinstance(v, (list, tuple, np.ndarray)) else [v]
    if count is not None and len(vals) != count:
        raise field_error(ConfigError, "noise_std", v, rule)
    if any(isinstance(x, bool) or not isinstance(x, numbers.Real) or not math.isfinite(x) or x < 0
           for x in vals):
        raise field_error(ConfigError, "noise_std", v if count else
                          (list(vals) if len(vals) > 1 else vals[0]), rule)
    return tuple(float(x) for x in vals)


def limits_pair(name: str, v) -> tuple:
    """Joint limits (lo, hi) [rad] as floats, lo < hi (±inf for none)."""
    pair = tuple(v) if isinstance(v, (list, tuple, np.ndarray)) else ()
    if len(pair) != 2 or not all(isinstance(x, numbers.Real) and not isinstance(x, bool)
                                 and not math.isnan(x) for x in pair) or not pair[0] < pair[1]:
        raise field_error(ConfigError, name, v, "two numbers lo < hi [rad]")
    return float(pair[0]), float(pair[1])


def resolve_plant(plant):
    """A plant object from a registry name or a plant."""
    return registered_plant(plant) if isinstance(plant, str) else plant


def build_controller(plant, name: str, settings: dict | None = None, params=None,
                     control_rate: float = 1000.0):
    """The registry's controller ``name`` for ``plant``, its ``settings`` checked against the
    dataclass its registration declares (unknown keys and bad values named)."""
    check_pair(plant.name, name)
    cls = controller_settings(name)
    kw = dict(settings or {})
    kw = kw if cls is None else filled(build(cls, kw, plant), plant)
    return make_controller(name, plant, params=params, control_rate=control_rate, **kw)


def _as_controller(plant, controller, settings, params, rate):
    if isinstance(controller, str):
        return build_controller(plant, controller, settings, params, rate)
    _no_settings(settings)
    return controller


def _no_settings(settings: dict) -> None:
    """Settings refused for a controller given as an object (its own are set)."""
    if settings:
        k = sorted(settings)[0]
        raise field_error(ConfigError, k, settings[k], "a setting of a controller given by name "
                          "(this one is an object)")


def _kernels_of(ctrl, what, engine: str = "compiled"):
    """The controller's compiled kernels; None when it runs on the Python engine (``engine``
    "python", or "auto" and it has no compiled form)."""
    if engine not in ("auto", "compiled", "python"):
        raise field_error(ConfigError, "engine", engine, "'auto', 'compiled' or 'python'")
    make = getattr(ctrl, "compiled", None)
    kernels = make() if callable(make) and engine != "python" else None
    if kernels is None and (engine == "compiled" or not callable(ctrl)):
        raise field_error(ConfigError, "controller", what, "a controller with a compiled form " + (
            "(compiled() is None: a single run takes it on engine='python')" if engine == "compiled"
            else "or callable as controller(t, measured) -> inputs"))
    return kernels


def simulate_plant(plant, controller, initial_state, duration: float, *, params=None,
                   plant_params=None, settings: RunSettings | None = None,
                   controller_settings_: dict | None = None,
                   rng: np.random.Generator | None = None, engine: str = "auto", pushes=()):
    """One recorded run of ``controller`` on ``plant`` (a registry name or a plant).

    ``params`` the controller's model (default: the plant's parameters), ``plant_params`` the
    simulated plant (default: the model), ``settings`` a :class:`RunSettings`, ``rng`` the
    generator of the measurement noise (drawn first), then of the rig's model error and its
    actuators' noise. ``engine``: "compiled" (the numba loop: a controller whose
    ``compiled()`` gives kernels), "python" (:mod:`dipc.sim.python_engine`, calling
    ``controller(t, measured)``) or "auto" (compiled when possible). ``pushes``: (time [s],
    state increments) pairs. Returns a :class:`~dipc.Trajectory` in the plant's state and input
    order; its metadata names the plant, its states and inputs, the controller's settings and
    the run's metrics (``success``, …).
    """
    run = one_run(plant, controller, initial_state, duration, params=params,
                  plant_params=plant_params, settings=settings,
                  controller_settings_=controller_settings_, rng=rng, engine=engine, pushes=pushes)
    return _trajectory(controller, duration, **run)


def one_run(plant, controller, initial_state, duration: float, *, params=None, plant_params=None,
            settings=None, controller_settings_=None, rng=None, engine="auto", pushes=()) -> dict:
    """:func:`simulate_plant`'s run before its record (what :func:`dipc.simulate` makes its 0.1
    record from): the plant ``pl``, the checked settings ``rs``, the controller ``ctrl``, the
    start ``s0``, the ``model`` and ``simulated`` parameters, the loop's result ``r``
    (:func:`dipc.loop.run`) and the ``engine`` that ran it."""
    pl = resolve_plant(plant)
    rs = (settings or RunSettings()).for_plant(pl)
    model = pl.params if params is None else params
    simulated = model if plant_params is None else plant_params
    s0 = pl.check_state(initial_state, "initial_state")
    ctrl = _as_controller(pl, controller, controller_settings_, model, rs.control_rate)
    kernels = _kernels_of(ctrl, controller, engine)
    if kernels is None and rs.rig is not None:
        raise field_error(ConfigError, "rig", "set", "no rig on the Python engine (a controller "
                          "with a compiled form)")
    kicks = _check_pushes(pushes, rs.dt, pl.n_state)
    n = check_run_size(duration, rs, "compiled" if kernels is not None else "python")
    noise = draw_noise_std(rs.noise_array(pl), n + 1, rng)
    rig = rs.rig_arrays(pl, model, simulated, n, rng)
    simulated = rig[3]
    reset = getattr(ctrl, "reset", None)
    if callable(reset):
        reset()
    rows = _kick_rows(kicks, pl.n_state) if kicks else None
    r = _run(pl, simulated.as_array(), ctrl, kernels, s0, n, rs, noise, rig, rows)
    return {"pl": pl, "rs": rs, "ctrl": ctrl, "s0": s0, "model": model, "simulated": simulated,
            "r": r, "engine": "compiled" if kernels is not None else "python"}


def _run(pl, simulated, ctrl, kernels, s0, n, rs, noise, rig, pushes) -> dict:
    """The one place a single run goes to a loop: the compiled one (:func:`dipc.loop.run`)
    or, for a controller without kernels, the Python engine."""
    if kernels is None:
        return run_python(pl, simulated, ctrl, s0, n, rs, noise, pushes,
                          getattr(ctrl, "catch_mode", None))
    rc, pe, un, _ = rig
    return loop.run(pl, kernels, loop.Sim(simulated, s0, n, rs.dt, rs.substeps, rs.u_max_array(pl),
                                          rs.box(pl), noise, rs.delay, rs.record_every),
                    loop.RigArrays(rc, pe, un, pushes))


def _trajectory(controller, duration, pl, rs, ctrl, s0, model, simulated, r, engine):
    """The Trajectory of a run (:func:`one_run`), with its metadata and events."""
    names = tuple(getattr(ctrl, "mode_names", ("open_loop",)))
    reason = loop.REASONS[r["reason"]]
    own = getattr(ctrl, "settings", None)
    own = own() if callable(own) else own
    own = {k: v for k, v in own.items() if k != "type"} if isinstance(own, dict) else {}
    meta = {"plant": pl.name, "state_names": list(pl.state.names),
            "input_names": list(pl.inputs.names), "state_units": list(pl.state.units),
            "input_units": list(pl.inputs.units),
            "controller": {"kind": controller if isinstance(controller, str) else type(ctrl).__name__,
                           **own},
            "params": model.as_dict(), "sim": rs.as_dict(), "initial_state": s0.tolist(),
            "duration": float(duration), "engine": engine,
            "metrics": {"success": r["success"], "t_catch": r["t_catch"], "t_end": r["t_end"],
                        "stop_reason": reason, "energy_spent": r["work"],
                        **{f"max_abs_{u}": float(v) for u, v in zip(pl.inputs.names, r["peak_u"], strict=True)},
                        **{f"max_abs_{s}": float(v) for s, v in zip(pl.state.names, r["peak_s"], strict=True)},
                        **r["controller"]}}
    if simulated is not model:
        meta["plant_params"] = simulated.as_dict()
    traj = Trajectory(t=r["t"], states=r["states"], inputs=r["inputs"], modes=r["modes"],
                      mode_names=names, scenario=meta, stop_reason=reason)
    modes = r["modes"]
    for i in np.flatnonzero(np.diff(modes, prepend=modes[:1] - 1) != 0) if len(modes) else ():
        code = int(modes[i])
        traj.events.append(Event(float(r["t"][i]), "mode",
                                 {"mode": names[code] if 0 <= code < len(names) else str(code)}))
    if reason != "duration":
        traj.events.append(Event(float(r["t"][-1]), "stop", {"reason": reason}))
    return traj


#: the simulator settings of a batch and their defaults (RunSettings fields)
_SIM_DEFAULTS = {"control_rate": 1000.0, "substeps": None, "u_max": np.inf, "noise_std": 0.0,
                 "rail": math.inf, "delay": 0, "joint_limits": (), "rig": None}
#: simulator settings of simulate_many_plant (the rest are the controller's settings)
SIM_KEYS = tuple(_SIM_DEFAULTS)


@dataclass
class _All:
    """One value for every run of a batch (a setting given once), indexed like a list."""

    value: object

    def __getitem__(self, i):
        return self.value


def _rows(name, value, runs, width):
    """A value for every run: a scalar or a ``width``-vector for all (an :class:`_All`), or a
    list / (runs, width) array of one per run."""
    if width is None:
        if not (isinstance(value, list) or isinstance(value, np.ndarray) and value.ndim == 1):
            return _All(value)
        if len(value) != runs:
            raise field_error(ConfigError, name, f"{len(value)} values", f"one value or {runs} (one per run)")
        return list(value) if isinstance(value, list) else value.tolist()
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise field_error(ConfigError, name, value, "numbers") from None
    if arr.ndim == 0:
        return _All((float(arr),) * width)
    if arr.shape == (width,):
        return _All(tuple(arr.tolist()))
    if arr.shape == (runs, width):
        return [tuple(r) for r in arr.tolist()]
    if width == 1 and arr.shape == (runs,):   # one number per run of a one-entry vector
        return [(float(v),) for v in arr]
    raise field_error(ConfigError, name, f"shape {arr.shape}", f"shape ({width},) or ({runs}, {width})")


def simulate_many_plant(initial_states, duration: float = 8.0, *, plant="dipc", controller="lqr",
                        params=None, seed: int | None = None, trajectories: int | None = None,
                        threads: int | None = None, pushes=None, disturbance=None,
                        **settings) -> dict[str, np.ndarray]:
    """Any compiled controller of the registry on any plant, one run per row of
    ``initial_states`` (runs × the plant's states), in parallel on the one compiled loop.

    ``pushes``: a list of (time [s], state increments) for every run, or one such list per run.
    ``disturbance``: external torques per control step and coordinate, for every run or one
    array per run, added after the input limit; a passive joint's entry has no effect
    (:func:`dipc.sim.checks.disturbance_rows`). ``settings``: those of :class:`RunSettings`
    (:data:`SIM_KEYS`), ``plant_<field>`` (the simulated plant differs from the model
    ``params``), ``plant_params`` (the simulated plants themselves), and the controller's own
    (those its registration declares, e.g. ``q``, ``r`` for ``lqr``). Each, and ``params``, may
    be one value for all runs or one per run (a list, or a (runs, k) array for a vector). A
    controller is built once per distinct (model, settings, rate). The random numbers come from
    ``seed`` in the order :func:`run_prepared` documents. Returns ``success``, ``t_catch``,
    ``stop_reason``, ``t_end``, ``final_state``, ``max_abs_u`` (runs × inputs),
    ``max_abs_state``, ``max_abs_state_before_catch``, ``energy_spent`` and the controller's
    metrics (empty arrays of these keys for no runs).
    """
    batch = prepare_batch(initial_states, duration, pushes, plant=plant, controller=controller,
                          params=params, **settings)
    batch["disturbance"] = disturbance_rows(disturbance, batch["x0"].shape[0], batch["plant"])
    return run_prepared(batch, seed=seed, trajectories=trajectories, threads=threads)


def prepare_batch(initial_states, duration, pushes=None, **kw) -> dict:
    """:func:`prepare_many` with the pushes, a bad value of one run named with its index."""
    try:
        batch = prepare_many(initial_states, duration, **kw)
    except RunError as exc:
        raise ConfigError(f"{exc}{f' (run {exc.run})' if exc.runs > 1 else ''}") from None
    batch["pushes"] = push_rows(pushes, batch["x0"].shape[0], batch["plant"].n_state, batch["dt"])
    return batch


class RunError(ConfigError):
    """A setting that is wrong for one run of a batch (``run``: its index, of ``runs``)."""

    def __init__(self, message: str, run: int, runs: int):
        super().__init__(message)
        self.run, self.runs = run, runs


def prepare_many(initial_states, duration: float = 8.0, *, plant="dipc", controller="lqr",
                 params=None, plant_params=None, **settings) -> dict:
    """Everything :func:`simulate_many_plant` builds before it runs: every setting checked and
    every controller built (one per distinct model, settings and rate). Runs that share every
    value are checked and built once. A bad value of one run raises :class:`RunError` naming
    it. What studies call to check a plan before it starts."""
    pl = resolve_plant(plant)
    x0 = _starts(pl, initial_states)
    check_duration(duration)
    cols = _columns(pl, controller, params, plant_params, dict(settings), x0.shape[0])
    return _assemble(pl, controller, cols, x0, duration)


def _starts(pl, initial_states) -> np.ndarray:
    nst = pl.n_state
    try:
        x0 = np.asarray(initial_states, dtype=np.float64)
    except (TypeError, ValueError):
        raise field_error(StateError, "initial_states", initial_states,
                          f"an (n, {nst}) array of numbers") from None
    if x0.ndim == 1 and x0.shape == (nst,):
        x0 = x0[None, :]
    if x0.size == 0 and x0.ndim <= 2:
        x0 = x0.reshape(0, nst)   # no runs: a batch of empty results
    if x0.ndim != 2 or x0.shape[1] != nst or not np.all(np.isfinite(x0)):
        raise field_error(StateError, "initial_states", f"shape {x0.shape}",
                          f"a finite (n, {nst}) array of {pl.name} states {pl.state.symbols}")
    return x0


def _columns(pl, controller, params, plant_params, settings: dict, runs: int) -> dict:
    """Every per-run value of a batch as a column (a list, or an :class:`_All`)."""
    widths = {"u_max": pl.n_input, "noise_std": pl.n_state}
    sim = {k: _rows(k, settings.pop(k, d), runs, widths.get(k)) for k, d in _SIM_DEFAULTS.items()}
    changes = {k[6:]: settings.pop(k) for k in list(settings) if k.startswith("plant_")}
    for k in changes:
        if k not in pl.param_fields:
            raise field_error(ConfigError, "plant_" + k, changes[k],
                              "plant_<field> with a field of the " + pl.name + ": "
                              + ", ".join(pl.param_fields))
    if isinstance(controller, str):
        cls = controller_settings(controller)
        cw = {s.name: (len(s.components) if s.is_vector else None)
              for s in (describe(cls, pl) if cls is not None else [])}
        ctrl = {k: _rows(k, v, runs, cw.get(k)) for k, v in settings.items()}
    else:
        _no_settings(settings)
        ctrl = {}
    cols = {"sim": sim, "ctrl": ctrl,
            "plant": {k: _rows("plant_" + k, v, runs, None) for k, v in changes.items()},
            "model": _param_column(pl, "params", params, runs, pl.params),
            "simulated": _param_column(pl, "plant_params", plant_params, runs, None)}
    if runs == 0:   # no run: the controller of the values given once (for its metric names)
        cols["sim"] = {k: c if isinstance(c, _All) else _rows(k, _SIM_DEFAULTS[k], 0, widths.get(k))
                       for k, c in sim.items()}
        for part in ("ctrl", "plant"):
            cols[part] = {k: c for k, c in cols[part].items() if isinstance(c, _All)}
        for part, default in (("model", pl.params), ("simulated", None)):
            cols[part] = cols[part] if isinstance(cols[part], _All) else _All(default)
    return cols


def _param_column(pl, name, value, runs, default):
    """One parameter set of the plant for all runs, or a list of one per run."""
    if value is None:
        return _All(default)
    many, kind = isinstance(value, (list, tuple)), type(pl.params)
    if many and len(value) != runs:
        raise field_error(ConfigError, name, f"{len(value)} parameter sets", f"one or {runs}")
    bad = [v for v in (value if many else [value]) if not isinstance(v, kind)][:1]
    if bad:
        raise field_error(ConfigError, name, type(bad[0]).__name__,
                          f"a {kind.__name__} of the {pl.name} (or one per run)")
    return list(value) if many else _All(value)


def _hashable(v):
    if isinstance(v, dict):
        return tuple(sorted((k, _hashable(x)) for k, x in v.items()))
    if isinstance(v, (list, tuple)):
        return tuple(_hashable(x) for x in v)
    if isinstance(v, np.ndarray):
        return tuple(v.ravel().tolist())
    return v


def _groups(cols: dict, runs: int) -> list:
    """(first run, its rows) of each set of runs that share every value, in the order of their
    first runs (rows: ``slice(None)`` when all runs are alike, else an index array)."""
    flat = [*cols["sim"].values(), *cols["ctrl"].values(), *cols["plant"].values(),
            cols["model"], cols["simulated"]]
    varying = [c for c in flat if not isinstance(c, _All)]
    if not varying:
        return [(0, slice(None))]
    groups: dict = {}
    for i in range(runs):
        sig = tuple(_hashable(c[i]) for c in varying)
        try:
            groups.setdefault(sig, []).append(i)
        except TypeError:            # a value that does not hash: a run alone
            groups[("run", i)] = [i]
    return [(idx[0], np.array(idx)) for idx in groups.values()]


def _group(pl, controller, cols, i, runs, duration, built):
    """(settings, run length, kernels, model, simulated plant's row, plant_<field> values) of
    the runs like run ``i``."""
    model, simulated = cols["model"][i], cols["simulated"][i]
    cset = {k: c[i] for k, c in cols["ctrl"].items()}
    fixed = {k: c[i] for k, c in cols["plant"].items()}
    base = model if simulated is None else simulated
    try:
        rs = RunSettings(**{k: c[i] for k, c in cols["sim"].items()}).for_plant(pl)
        n = check_run_size(duration, rs, recorded=False)  # before a design at its rate
        key = (id(model), rs.control_rate, _hashable(cset))
        if key not in built:
            ctrl = _as_controller(pl, controller, cset, model, rs.control_rate)
        if rs.rig is not None and rs.rig.model_error > 0 and simulated not in (None, model):
            raise ConfigError(f"rig.model_error = {rs.rig.model_error!r}: must be 0 when the "
                              "simulated plant is given (the error is drawn about the model; "
                              "plant_<field> values are kept)")
        with prefixed("plant_"):
            row = (base.replace(**fixed) if fixed else base).as_array()
    except DipcError as exc:
        raise RunError(str(exc), i, runs) from None
    if key not in built:
        built[key] = _kernels_of(ctrl, controller)
    return rs, n, built[key], model, row, fixed


def _assemble(pl, controller, cols, x0, duration) -> dict:
    """The batch's arrays, one row per run, filled once per group of alike runs."""
    runs, n, m = x0.shape[0], pl.n_state, pl.n_input
    built: dict = {}
    groups = [(idx, _group(pl, controller, cols, i, runs, duration, built))
              for i, idx in _groups(cols, runs)]
    first = common_kernels([g[2] for _, g in groups])
    if first is None or any(g[2].config.shape != first.config.shape
                            or g[2].memory.shape != first.memory.shape for _, g in groups):
        raise field_error(ConfigError, "controller settings", "per-run values that change the "
                          "controller's kernels", "values that keep one compiled form for the batch")
    rigged = any(g[0].rig is not None for _, g in groups)
    check_batch_memory(pl, runs, max(g[1] for _, g in groups),
                       per_run_bytes(pl, first.config.shape[0], len(first.metrics)), duration,
                       noisy=any(g[0].noise_std is not None for _, g in groups))
    p = len(pl.param_fields)
    b = {"plant": pl, "kernels": first, "x0": x0, "why": np.zeros(n, dtype=np.int64),
         "configs": np.empty((runs, first.config.shape[0])), "params": np.empty((runs, p)),
         "model_rows": np.empty((runs, p)), "n_steps": np.empty(runs, dtype=np.int64),
         "dt": np.empty(runs), "substeps": np.empty(runs, dtype=np.int64),
         "u_max": np.empty((runs, m)), "lo": np.empty((runs, n)), "hi": np.empty((runs, n)),
         "noise": np.empty((runs, n)), "delay": np.empty(runs, dtype=np.int64)}
    for idx, (rs, steps, k, model, row, _) in groups:
        b["configs"][idx], b["params"][idx], b["model_rows"][idx] = k.config, row, model.as_array()
        b["n_steps"][idx], b["dt"][idx], b["substeps"][idx] = steps, rs.dt, rs.substeps
        b["u_max"][idx], b["noise"][idx], b["delay"][idx] = rs.u_max_array(pl), rs.noise_array(pl), rs.delay
        b["lo"][idx], b["hi"][idx], why = rs.box(pl)
        b["why"] = np.maximum(b["why"], why)   # an entry's limit kind: the same wherever it is set
    b["rig"] = _rig_rows(pl, groups, runs) if rigged else None
    return b


def _rig_rows(plant, groups, runs):
    """The rig part of a batch: its configuration rows, the actuators' noise σ, each run's
    model-error fraction, model and plant_<field> values (Rig() for the runs without one)."""
    cache: dict = {}
    nrc = loop.no_rig(plant).shape[0]
    out = {"config": np.empty((runs, nrc)), "input_noise": np.empty((runs, plant.n_input)),
           "model_error": np.zeros(runs), "models": [None] * runs, "fixed": [None] * runs}
    for idx, (rs, _, _, model, _, fixed) in groups:
        rig = rs.rig or Rig()
        key = (rig, rs.dt, rs.substeps, rs.delay, rs.noise_std)
        if key not in cache:
            cache[key] = rig.config(plant, rs.dt, rs.substeps, rs.delay, rs.noise_array(plant))
        out["config"][idx], out["input_noise"][idx] = cache[key], rig.input_noise(plant)
        out["model_error"][idx] = rig.model_error
        for r in range(runs)[idx] if isinstance(idx, slice) else idx:
            out["models"][r], out["fixed"][r] = model, fixed
    return out


def per_run_bytes(plant, config_width: int, n_metrics: int) -> int:
    """Memory of one run of a batch beside its record and noise [B]: its rows of the
    configurations, plants, models, rig, limits and σ, and its metrics (with their copies)."""
    n, m, p = plant.n_state, plant.n_input, len(plant.param_fields)
    floats = (config_width + loop.no_rig(plant).shape[0] + 3 * p + 5 * n + 3 * m   # inputs
              + 8 * n + 4 * m + 2 * n_metrics + 24)                              # outputs
    return 8 * floats + 64   # and the stop reason's string


def check_batch_memory(plant, runs: int, longest: int, per_run: int, duration, noisy: bool,
                       trajectories: int | None = None, threads: int | None = None) -> None:
    """A batch's per-run arrays (``per_run`` bytes a run), its kept trajectories (every
    ``trajectories``-th of ``longest`` samples) and the noise of its runs in flight, within
    ``dipc.sim.LIMITS['bytes']``; refused in one line naming what to change."""
    n, m = plant.n_state, plant.n_input
    fixed = runs * per_run
    kept = runs * (longest // trajectories + 2) * 8 * (2 + n + m) if trajectories else 0
    in_flight = min(runs, threads or numba.get_num_threads())
    noise = in_flight * (longest + 1) * 8 * (n + m) if noisy else 0
    if fixed + kept + noise <= LIMITS["bytes"]:
        return
    parts = ([f"the configurations and metrics of {runs} runs (~{per_run} bytes each)"]
             + [f"{runs} trajectories kept every {trajectories} samples"] * bool(kept)
             + [f"the noise of {in_flight} runs in flight"] * bool(noise))
    what = (f"{' and '.join(parts)} need ~{fixed + kept + noise:.3g} bytes, more than the limit "
            f"of {LIMITS['bytes']:.3g} (dipc.sim.LIMITS['bytes'])")
    if fixed > LIMITS["bytes"]:
        raise ConfigError(f"initial_states = {runs} runs: must be at most "
                          f"{LIMITS['bytes'] // per_run} runs per call: {what}")
    if kept:
        raise field_error(ConfigError, "trajectories", trajectories,
                          f"a larger k, or fewer runs or a shorter duration per call: {what}")
    raise field_error(ConfigError, "duration", duration, f"shorter, or fewer threads: {what}")


def run_prepared(batch: dict, seed: int | None = None, trajectories: int | None = None,
                 threads: int | None = None) -> dict[str, np.ndarray]:
    """Run a batch :func:`prepare_many` built.

    The random numbers of a batch, all from ``seed`` (None: fresh entropy from the OS), in one
    order whatever the face that called (docs/decisions.md, "One draw order"):
    1. ``numpy.random.default_rng(seed).integers(0, 2**31 - 1, size=runs)``: one seed per run,
       in run order; the loop draws that run's measurement noise and the rig's input noise
       from it, so a run's noise does not depend on the thread that runs it;
    2. with a rig whose ``model_error`` > 0: each such run's simulated plant
       (:func:`dipc.rig.draw_model_error` about its model, in run order), from a generator of
       its own, ``numpy.random.default_rng([seed, 1])``, so that a model error moves no noise
       seed and the first k runs of a batch draw what a batch of those k runs draws.
    """
    for name, v, lo, more in (("seed", seed, 0, ""),
                              ("trajectories", trajectories, 1, " (keep every k-th sample)")):
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo):
            raise field_error(ConfigError, name, v, f"None or an integer ≥ {lo}{more}")
    check_threads(threads)
    runs = batch["x0"].shape[0]
    pl, kernels = batch["plant"], batch["kernels"]
    check_batch_memory(pl, runs, int(batch["n_steps"].max(initial=0)),
                       per_run_bytes(pl, batch["configs"].shape[1], len(kernels.metrics)),
                       None, bool(np.any(batch["noise"] > 0)) or batch.get("rig") is not None,
                       trajectories, threads)
    if runs == 0:
        return _no_runs(pl, kernels, trajectories)
    seeds = np.random.default_rng(seed).integers(0, 2**31 - 1, size=runs, dtype=np.int64)
    rig = batch.get("rig")
    params = batch["params"]
    rig_arrays = loop.RigArrays(pushes=batch.get("pushes"), disturbance=batch.get("disturbance"))
    if rig is not None:
        rng = np.random.default_rng(None if seed is None else [seed, 1])
        params = model_error_rows(params, rig["models"], rig["model_error"], rng, rig["fixed"])
        rig_arrays = rig_arrays._replace(config=rig["config"], model=batch["model_rows"],
                                         input_noise=rig["input_noise"])
    runs_ = loop.Batch(params, batch["x0"], batch["n_steps"], batch["dt"], batch["substeps"],
                       batch["u_max"], (batch["lo"], batch["hi"], batch["why"]), batch["noise"],
                       seeds, batch["delay"])
    r = call_threaded(threads, loop.run_batch, pl, kernels, batch["configs"], runs_, rig_arrays,
                      trajectories)
    out = {"success": r["success"], "t_catch": r["t_catch"],
           "stop_reason": np.array([loop.REASONS[int(c)] for c in r["reason"]]),
           "t_end": r["t_end"], "final_state": r["final"], "max_abs_u": r["peak_u"],
           "max_abs_state": r["peak_s"], "max_abs_state_before_catch": r["peak_before"],
           "energy_spent": r["work"], **r["controller"]}
    if trajectories is not None:
        out.update(t=r["t"], states=r["states"], inputs=r["inputs"], modes=r["modes"])
    return out


def _no_runs(pl, kernels, trajectories) -> dict[str, np.ndarray]:
    """What :func:`run_prepared` returns for a batch of no runs: every key, no rows."""
    n, m = pl.n_state, pl.n_input
    out = {"success": np.zeros(0, dtype=bool), "t_catch": np.empty(0),
           "stop_reason": np.array([], dtype=str), "t_end": np.empty(0),
           "final_state": np.empty((0, n)), "max_abs_u": np.empty((0, m)),
           "max_abs_state": np.empty((0, n)), "max_abs_state_before_catch": np.empty((0, n)),
           "energy_spent": np.empty(0), **{k: np.empty(0) for k in kernels.metrics}}
    if trajectories is not None:
        out.update(t=np.empty((0, 0)), states=np.empty((0, 0, n)), inputs=np.empty((0, 0, m)),
                   modes=np.empty((0, 0), dtype=np.int64))
    return out


def model_error_rows(params_rows, models, fractions, rng, fixed=None):
    """The simulated plants' parameter rows with each run's model error drawn (in run order,
    from ``rng``) about its model (:func:`dipc.rig.draw_model_error`), then the fields a run
    sets explicitly (``fixed[i]``, its ``plant_<field>`` values) put back: a sweep of one plant
    parameter under a model error has that parameter as swept and the others drawn."""
    if not np.any(np.asarray(fractions) > 0):
        return params_rows
    out = params_rows.copy()
    for i, f in enumerate(fractions):
        if f > 0:
            drawn = draw_model_error(models[i], float(f), rng)
            if fixed is not None and fixed[i]:
                drawn = drawn.replace(**fixed[i])
            out[i] = drawn.as_array()
    return out


__all__ = ["RunSettings", "simulate_plant", "simulate_many_plant", "prepare_many", "run_prepared",
           "prepare_batch", "RunError", "build_controller", "check_batch_memory", "per_run_bytes",
           "resolve_plant", "SIM_KEYS"]
