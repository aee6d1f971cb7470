"""Simulate the plant under a sampled (zero-order-hold) controller.

The plant is integrated with fixed-step RK4 (``substeps`` steps per control period); the
controller sees the state sampled at the control rate, optionally delayed by ``delay`` samples
and corrupted by Gaussian noise drawn from a seeded ``numpy.random.Generator``; its outputs are
saturated and held until the next sample. A run stops early, with the reason recorded, when the
state goes non-finite, the cart leaves the rail or link 1 leaves its joint limits.

:func:`simulate_ivp` is the independent checking path: each hold interval is integrated by
``scipy.integrate.solve_ivp`` at tight tolerance.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import warnings
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from .. import _physics as ph
from .._version import __version__
from ..control import SwingUpConfig, SwingUpController, check_control_rate
from ..core.registry import plant as registered
from ..errors import ConfigError, DipcWarning, SimulationError, field_error
from ..model import STATE_NAMES, check_state, link2_energy
from ..params import Params
from . import _core as sc
from ._core import REASONS
from .checks import (  # noqa: F401 (dipc.sim's names since 0.1: the checks live below sim and runs)
    LIMITS,
    MAX_STEP,
    NOISE_BYTES,
    PYTHON_SAMPLE_BYTES,
    SAMPLE_BYTES,
    check_duration,
    check_run_size,
    draw_noise_std,
    push_rows,
    rig_rk4_per_sample,
)
from .runs import RunSettings, _noise_tuple, _positive_tuple, limits_pair, one_run
from .trajectory import Event, Trajectory, mode_label

#: a start angle |θ1| or |θ2| above this [rad] (two turns) is almost surely in degrees: warned
DEGREES_HINT = 4 * math.pi


@dataclass(frozen=True)
class SimConfig:
    """How a run is simulated. Rates in Hz, limits in SI units, ``delay`` in control samples.

    ``substeps`` RK4 steps integrate each control period; by default as many as keep the step at
    or below ``MAX_STEP`` = 1 ms (1 at 1 kHz, 5 at 200 Hz). At 1 kHz one RK4 step per period
    stays within 2e-7 (rad, m) of a tight-tolerance ``solve_ivp`` over the paper's 8 s run and
    changed no outcome in 1,000 random starts; ``substeps = 4`` (0.25 ms) is within 1e-9 at
    2.2 times the cost (benchmarks/accuracy.py, docs/decisions.md). ``noise_std`` is the
    standard deviation of the measurement noise on each of the six states (one number: the
    same on all six).
    ``th1_limits`` are joint-1 limits [rad] on the unwrapped θ1 that end the run. ``rig`` the
    real rig's sensors, estimator, actuators, friction and model error (a :class:`dipc.rig.Rig`
    or a dict of its fields; None: the ideal loop; compiled engine only).
    """

    control_rate: float = 1000.0
    substeps: int | None = None
    u1_max: float = math.inf
    u2_max: float = math.inf
    rail: float = math.inf
    th1_limits: tuple = (-math.inf, math.inf)
    noise_std: tuple = field(default=(0.0,) * 6)
    delay: int = 0
    record_every: int = 1
    rig: object = None

    def __post_init__(self) -> None:
        # one validation path: RunSettings checks the fields the two share (same names), its
        # helpers the DIPC's names for the others (u1_max, u2_max, th1_limits, six σ)
        rs = RunSettings(control_rate=self.control_rate, substeps=self.substeps, rail=self.rail,
                         delay=self.delay, record_every=self.record_every, rig=self.rig)
        u = _positive_tuple("u1_max", self.u1_max, True) + _positive_tuple("u2_max", self.u2_max, True)
        lim = limits_pair("th1_limits", self.th1_limits)
        ns = self.noise_std
        if isinstance(ns, numbers.Real) and not isinstance(ns, bool):
            ns = (ns,) * 6          # one number: the same on all six states
        ns = _noise_tuple(ns, "6 finite numbers ≥ 0 (or one, for all six)", 6)
        rs = dataclasses.replace(rs, u_max=u, joint_limits={"joint1": lim}, noise_std=ns)
        checked = {name: getattr(rs, name) for name in ("control_rate", "substeps", "rail",
                                                         "delay", "record_every", "rig")}
        checked.update(u1_max=u[0], u2_max=u[1], th1_limits=lim, noise_std=ns, _run=rs)
        for name, v in checked.items():
            object.__setattr__(self, name, v)

    def run_settings(self) -> RunSettings:
        """These settings as the generic :class:`dipc.sim.runs.RunSettings` every plant's run
        takes (u_max = (u1_max, u2_max), joint_limits = {"joint1": th1_limits})."""
        return self._run

    @property
    def dt(self) -> float:
        return 1.0 / self.control_rate

    def as_dict(self) -> dict:
        d = {f.name: list(v) if isinstance(v := getattr(self, f.name), tuple) else v
             for f in dataclasses.fields(self) if f.name != "rig"}
        return d if self.rig is None else {**d, "rig": self.rig.as_dict()}


def swingup_controller(params: Params, config=None, sim: SimConfig | None = None) -> SwingUpController:
    """A :class:`SwingUpController` matched to a simulation: its control rate, and the
    simulator's actuator limits unless the controller's own are set (a controller knows its
    hardware)."""
    sim = SimConfig() if sim is None else sim
    config = matched_limits(SwingUpConfig() if config is None else config, sim)
    return SwingUpController(params, config, control_rate=sim.control_rate)


def matched_limits(config, sim: SimConfig):
    """``config`` with the simulator's actuator limits where its own are unset (inf)."""
    changes = {k: getattr(sim, k) for k in ("u1_max", "u2_max")
               if math.isinf(getattr(config, k)) and math.isfinite(getattr(sim, k))}
    return config.replace(**changes) if changes else config


def warn_if_degrees(states, field: str = "initial_state") -> None:
    """One :class:`~dipc.errors.DipcWarning` when a start angle looks like degrees
    (|θ1| or |θ2| > :data:`DEGREES_HINT` = 4π rad, two turns): angles are in radians."""
    s = np.asarray(states, dtype=float).reshape(-1, 6)
    if s.shape[0] == 1 and abs(s[0, 2]) <= DEGREES_HINT and abs(s[0, 4]) <= DEGREES_HINT:
        return  # the common case, without array work (simulate checks every start)
    big = np.abs(s[:, [2, 4]]) > DEGREES_HINT
    if not big.any():
        return
    row = int(np.flatnonzero(big.any(axis=1))[0])
    where = f"{field}[{row}]" if s.shape[0] > 1 or np.ndim(states) == 2 else field
    bad = [(STATE_NAMES[j], float(s[row, j])) for j in (2, 4) if abs(s[row, j]) > DEGREES_HINT]
    shown = ", ".join(f"{where}.{name} = {v:g}" for name, v in bad)
    fixes = ", ".join(f"{v:g}° = {_pi_expression(v)}" for _, v in bad)
    warnings.warn(DipcWarning(
        f"{shown}: more than two turns (4π rad); if that is in degrees, angles are in radians: "
        f"write {fixes}"), stacklevel=3)


def _pi_expression(degrees: float) -> str:
    """``90`` → ``'pi/2'``, ``-120`` → ``'-2*pi/3'``; otherwise the radians as a number."""
    frac = Fraction(degrees / 180.0).limit_denominator(360)
    if abs(float(frac) - degrees / 180.0) > 1e-12:
        return f"{math.radians(degrees):.6g}"
    num, den = frac.numerator, frac.denominator
    head = {1: "pi", -1: "-pi"}.get(num, f"{num}*pi")
    return head if den == 1 else f"{head}/{den}"


def draw_noise(config: SimConfig, n_samples: int, rng: np.random.Generator | None) -> np.ndarray:
    """Measurement noise for ``n_samples`` samples, (n, 6), or (0, 6) when there is none."""
    return draw_noise_std(config.noise_std, n_samples, rng)


def _record(params, controller, config, s0, duration, engine, r) -> Trajectory:
    """The 0.1 record of a run (the loop's dict ``r``): ``scenario`` with ``params`` the
    simulated plant's and ``model_params`` the controller's model, written only when it
    differs from the plant; a ``mode`` event (with E2) at the first sample and at every
    sample where the mode changes; a ``stop`` event after an early stop."""
    settings = controller.settings() if hasattr(controller, "settings") else {"type": type(controller).__name__}
    rec = {"params": params.as_dict(), "E2T": params.E2T, "controller": settings,
           "sim": config.as_dict(), "initial_state": [float(v) for v in s0],
           "duration": float(duration), "engine": engine, "dipc_version": __version__}
    model = getattr(controller, "params", None)
    if isinstance(model, Params) and model != params:
        rec["model_params"] = model.as_dict()
    t, modes, reason = r["t"], np.asarray(r["modes"]), REASONS[r["reason"]]
    names = tuple(getattr(controller, "mode_names", ("open_loop",)))
    traj = Trajectory(t=t, states=r["states"], inputs=r["inputs"], modes=modes,
                      mode_names=names, stop_reason=reason, scenario=rec)
    if len(t):
        at = np.concatenate([[0], np.flatnonzero(modes[1:] != modes[:-1]) + 1])
        e2 = link2_energy(params, np.asarray(r["states"])[at])   # one check of the rows
        traj.events = [Event(float(t[i]), "mode", {"mode": mode_label(names, modes[i]), "E2": e})
                       for i, e in zip(at, e2.tolist(), strict=True)]
    if reason != "duration":
        traj.events.append(Event(float(t[-1]), "stop", {"reason": reason}))
    return traj


def simulate(params: Params, controller, initial_state, duration: float,
             config: SimConfig | None = None, rng: np.random.Generator | None = None,
             engine: str = "auto", plant: Params | None = None, pushes=()) -> Trajectory:
    """Run ``controller`` on the plant from ``initial_state`` for ``duration`` seconds.

    ``params`` are the plant's parameters (``plant`` overrides them, to simulate a plant that
    differs from the one the controller was built for). ``engine`` is ``"compiled"`` (the
    numba closed loop: any controller whose ``compiled()`` gives kernels), ``"python"`` (a Python loop over
    samples, any controller) or ``"auto"`` (compiled when possible). Both engines use the same
    integrator and give the same trajectory to rounding.

    The DIPC's face of :func:`dipc.sim.runs.simulate_plant` (one validation path, one draw
    order: the noise, then the rig's model error, then its actuators' noise): it adds the
    checks of the paper's controller, the 0.1 record (``scenario``) and the mode events with
    E2.
    """
    plant = params if plant is None else plant
    config = _checked(config, plant, controller)
    s0 = check_state(initial_state, "initial_state")
    if not callable(controller):
        raise field_error(SimulationError, "controller", type(controller).__name__,
                          "callable as controller(t, measured_state) -> (u1, u2)")
    if isinstance(controller, SwingUpController) and config.delay:
        check_control_rate(controller.config, config.control_rate, config.delay)
    own = getattr(getattr(controller, "plant", None), "name", "dipc")
    if own != "dipc":
        raise field_error(ConfigError, "controller", f"{type(controller).__name__} for {own!r}",
                          "a controller for the DIPC (dipc.simulate_plant and simulate_many(plant=...) "
                          "run other plants)")
    warn_if_degrees(s0)
    model = getattr(controller, "params", None)
    model = model if isinstance(model, Params) else params
    run = one_run(registered("dipc"), controller, s0, duration, params=model, plant_params=plant,
                  settings=config.run_settings(), rng=rng, engine=engine, pushes=pushes)
    if engine == "auto" and run["engine"] == "python":
        _note_python_engine(type(controller).__name__)
    return _record(plant, controller, config, s0, duration, run["engine"], run["r"])


#: SimConfig() made and checked once: it is frozen, so every run without one shares it
_default_config = functools.cache(SimConfig)


def _checked(config, params, controller) -> SimConfig:
    """The run's SimConfig (default: SimConfig()), checked with the plant's ``params`` and,
    for the paper's controller, its rate."""
    config = _default_config() if config is None else config
    if not isinstance(config, SimConfig):
        raise field_error(ConfigError, "config", type(config).__name__, "a SimConfig")
    if not isinstance(params, Params):
        raise field_error(ConfigError, "params", type(params).__name__, "a dipc.Params")
    if isinstance(controller, SwingUpController) and \
            abs(controller.control_rate - config.control_rate) > 1e-9 * config.control_rate:
        raise field_error(ConfigError, "control_rate", config.control_rate,
                          f"the controller's rate {controller.control_rate:g} Hz")
    return config


@functools.cache
def _note_python_engine(kind: str) -> None:
    """Say once per controller class (``kind``, its name) that it runs on the Python engine,
    and what that costs."""
    warnings.warn(f"{kind} has no compiled form: it runs on the Python engine, about 50x "
                  "slower than the compiled loop (docs/architecture.md: add a controller)",
                  DipcWarning, stacklevel=3)


def simulate_ivp(params: Params, controller, initial_state, duration: float,
                 config: SimConfig | None = None, rtol: float = 1e-12, atol: float = 1e-12) -> Trajectory:
    """The checking path: the same sampled controller, each hold interval by ``solve_ivp``
    (DOP853 at tight tolerance). No noise, delay or limits beyond saturation."""
    config = _checked(config, params, controller)
    s0 = check_state(initial_state, "initial_state")
    dt = config.dt
    n = check_run_size(duration, config, "solve_ivp")
    warn_if_degrees(s0)
    p, lims = params.as_array(), (config.u1_max, config.u2_max)
    controller.reset()
    from scipy.integrate import solve_ivp  # here: it is most of `import dipc`'s time

    def rhs(_t, y, u1, u2):
        a = ph.accelerations(p, y[0], y[1], y[2], y[3], y[4], y[5], u1, u2)
        return [y[1], a[0], y[3], a[1], y[5], a[2]]

    rows, s = [], s0.copy()
    for k in range(n + 1):
        t = k * dt
        u1, u2 = controller(t, s)
        u = tuple(min(max(float(v), -lim), lim) for v, lim in zip((u1, u2), lims, strict=True))
        rows.append((t, s, u, getattr(controller, "mode_code", 0)))
        if k < n:
            s = solve_ivp(rhs, (t, t + dt), s, method="DOP853", rtol=rtol, atol=atol,
                          args=u).y[:, -1].copy()
    ts, ss, us, ms = zip(*rows, strict=True)
    r = {"t": np.array(ts), "states": np.array(ss), "inputs": np.array(us),
         "modes": np.array(ms, dtype=np.int64), "reason": sc.R_DURATION}
    return _record(params, controller, config, s0, duration, "solve_ivp", r)


__all__ = ["SimConfig", "simulate", "simulate_ivp", "draw_noise", "swingup_controller", "LIMITS",
           "check_run_size", "check_duration", "warn_if_degrees"]
