"""The environments' settings: one validated object per environment, defaults per plant.

Every keyword of ``gymnasium.make("dipc/...", **settings)`` is a field of :class:`EnvSettings`;
a bad value is one :class:`dipc.ConfigError` naming the field and what it may be.
"""

from __future__ import annotations

import dataclasses
import math
import numbers

import numpy as np

from .._util.values import close_key
from ..core.registry import plant as registered_plant
from ..errors import ConfigError, field_error
from ..sim import LIMITS, MAX_STEP, SimConfig, check_run_size
from ..sim.checks import _auto_substeps

#: the input limits of each plant's environments, one per input [N or N·m]: a real actuator's.
#: DIPC: the peaks of the paper's Sec. VI run (22.3 N, 6.35 N·m; examples/actuator_limited.toml);
#: pendubot: 6 N·m (dfki's design C.1 motor limit for their leaderboard); triple: the DIPC's
#: cart force and joint-1 torque, and the same torque at joint 2.
U_MAX = {"dipc": (22.3, 6.35), "pendubot": (6.0,), "triple": (22.3, 6.35, 6.35)}
#: the rail's half length [m] of the plants with a cart (a 1 m rail)
RAIL = 0.5
#: the swing-up tasks: plants with a start hanging down and a target upright
TASKS = ("swingup", "balance")
STARTS = ("hanging", "upright", "uniform")


@dataclasses.dataclass(frozen=True)
class EnvSettings:
    """How an environment simulates, observes and scores. Rates in Hz, times in s, SI units.

    ``control_rate``: actions per simulated second (``dt = 1/control_rate``); ``substeps`` RK4
    steps per action (default: as many as keep the step ≤ 1 ms, as ``dipc.simulate``);
    ``duration``: the time limit (truncation) [s]; ``u_max``: the input limits the normalized
    action [−1, 1] is scaled to (default: the plant's entry of :data:`U_MAX`); ``rail``: the
    cart's half-rail [m] (leaving it terminates; ``inf`` for none; plants without a cart ignore
    it); ``max_tilt``: a link more than this [rad] from upright terminates (``inf``: never; the
    balance task's default 0.6); ``start``: the start distribution of :meth:`reset`
    (``"hanging"``, ``"upright"`` or ``"uniform"``; see docs/gym.md); ``start_noise``: the
    half-width of the uniform perturbation of every state entry at the start [SI];
    ``noise_std``: the sensor's Gaussian noise on each state entry (one number: the same on
    all) before the angles become sin/cos; ``delay``: the sensor's delay [steps];
    ``params``: the simulated plant's parameters (a preset name or a parameter object; default
    the plant's default) — the model error when a policy's model differs;
    ``reward_x_scale`` [m] and ``reward_rate_scale`` [rad/s]: the reward's scales (default:
    the rail and 5 rad/s).
    """

    plant: str = "dipc"
    task: str = "swingup"
    control_rate: float = 250.0
    substeps: int | None = None
    duration: float | None = None
    u_max: tuple | None = None
    rail: float = RAIL
    max_tilt: float | None = None
    start: str | None = None
    start_noise: float = 0.05
    noise_std: tuple | float = 0.0
    delay: int = 0
    params: object = None
    reward_x_scale: float | None = None
    reward_rate_scale: float = 5.0

    def __post_init__(self) -> None:
        put = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731

        def number(name, rule, ok=lambda v: math.isfinite(v) and v > 0, default=None):
            v = getattr(self, name)   # a number field (None: ``default``)
            v = default if v is None else v
            if isinstance(v, bool) or not isinstance(v, numbers.Real) or math.isnan(v) or not ok(float(v)):
                raise field_error(ConfigError, name, v, rule)
            put(name, float(v))

        pl = registered_plant(self.plant) if isinstance(self.plant, str) else None
        if pl is None:
            raise field_error(ConfigError, "plant", self.plant, "a plant name (dipc.plants())")
        if self.task not in TASKS:
            raise field_error(ConfigError, "task", self.task, "'swingup' or 'balance'")
        number("control_rate", "a finite number of Hz > 0")
        auto = _auto_substeps(self.control_rate)   # the fewest that keep the step ≤ MAX_STEP
        put("substeps", _integer("substeps", auto if self.substeps is None else self.substeps, 1))
        if self.dt / self.substeps > MAX_STEP * (1 + 1e-9):
            raise field_error(ConfigError, "substeps", self.substeps,
                              f"≥ {auto} at {self.control_rate:g} Hz "
                              f"(RK4 steps of at most {MAX_STEP * 1e3:g} ms)")
        number("duration", "a finite number of seconds > 0",
               default=10.0 if self.task == "swingup" else 5.0)
        if self.duration * self.control_rate >= 0.5:   # (shorter: refused below, as before)
            # an episode is one run: its RK4 steps within dipc.sim.LIMITS, as simulate's
            check_run_size(self.duration, SimConfig(control_rate=self.control_rate,
                                                    substeps=self.substeps), recorded=False)
        if self.max_steps < 1:
            raise field_error(ConfigError, "duration", self.duration,
                              f"at least one step ({self.dt:g} s at {self.control_rate:g} Hz)")
        m, n = pl.n_input, pl.n_state
        u = U_MAX[pl.name] if self.u_max is None and pl.name in U_MAX else self.u_max
        put("u_max", _vector("u_max", u, m, "a number > 0 per input (finite: the action is scaled "
                             "to it)", lambda v: math.isfinite(v) and v > 0))
        number("rail", "a number of m > 0 (inf for none)", lambda v: v > 0)
        number("max_tilt", "a number of rad > 0 (inf for none)", lambda v: v > 0,
               math.inf if self.task == "swingup" else 0.6)
        if self.start is None:
            put("start", "hanging" if self.task == "swingup" else "upright")
        if self.start not in STARTS:
            raise field_error(ConfigError, "start", self.start, "one of " + ", ".join(STARTS))
        number("start_noise", "a finite number ≥ 0", lambda v: math.isfinite(v) and v >= 0)
        put("noise_std", _vector("noise_std", self.noise_std, n,
                                 f"{n} finite numbers ≥ 0 (or one, for all)",
                                 lambda v: math.isfinite(v) and v >= 0))
        put("delay", _integer("delay", self.delay, 0))
        check_memory(self, 1, "delay", self.delay)
        if self.params is None:
            put("params", pl.params)
        elif isinstance(self.params, str):
            if self.params not in pl.presets:
                raise field_error(ConfigError, "params", self.params,
                                  f"a preset of {pl.name}: " + ", ".join(sorted(pl.presets)))
            put("params", pl.presets[self.params])
        elif not (hasattr(self.params, "as_array") and len(self.params.as_array()) == len(pl.param_fields)):
            raise field_error(ConfigError, "params", type(self.params).__name__,
                              f"a preset name or a parameter object of {pl.name}")
        number("reward_x_scale", "a finite number > 0",
               default=self.rail if math.isfinite(self.rail) else 1.0)
        number("reward_rate_scale", "a finite number > 0")

    @property
    def dt(self) -> float:
        """Simulated seconds per step [s]."""
        return 1.0 / self.control_rate

    @property
    def max_steps(self) -> int:
        """Steps before truncation."""
        return int(round(self.duration * self.control_rate))

    @property
    def model(self):
        """The plant of the registry."""
        return registered_plant(self.plant)

    def replace(self, **changes) -> EnvSettings:
        """A copy with ``changes``, checked as :meth:`of` checks its keywords."""
        return self.of(**{f.name: getattr(self, f.name) for f in dataclasses.fields(self)} | changes)

    @classmethod
    def of(cls, **settings) -> EnvSettings:
        """Settings from keywords, an unknown keyword refused by name."""
        names = {f.name for f in dataclasses.fields(cls)}
        for k in settings:
            if k not in names:
                near = close_key(k, sorted(names))
                hint = f" (did you mean {near[0]!r}?)" if near else ""
                raise field_error(ConfigError, k, settings[k],
                                  "a setting of the environment: " + ", ".join(sorted(names)) + hint)
        return cls(**settings)


#: memory of one environment [B per state entry]: its true and its sensor's state, noise, the
#: observation and scratch (the delay line and the vector env's noise chunks are counted apart)
ROW_ENTRY_BYTES = 8 * 8


def check_memory(settings: EnvSettings, rows: int, field: str, value, chunk: int = 0) -> None:
    """Refuse environments whose memory passes ``dipc.sim.LIMITS['bytes']`` (a delay of 1e9
    steps, 1e9 sub-environments: a raw MemoryError before), naming ``field`` and its largest
    value that fits. The memory of ``rows`` environments: each one's delay line (``delay + 1``
    states), ``chunk`` pre-drawn noise rows (the vector env's) and the rest."""
    noisy = any(v > 0 for v in settings.noise_std)
    need = float(rows) * settings.model.n_state * (8.0 * (settings.delay + 1)
                                                   + 8.0 * chunk * noisy + ROW_ENTRY_BYTES)
    if need <= LIMITS["bytes"]:
        return
    if field == "delay":
        most = int((LIMITS["bytes"] / (rows * settings.model.n_state) - ROW_ENTRY_BYTES
                    - 8.0 * chunk) / 8.0) - 1
        what = f"an integer from 0 to {max(0, most)} steps"
    else:
        most = int(rows * LIMITS["bytes"] / need)
        what = f"an integer from 1 to {max(1, most)}"
    raise field_error(ConfigError, field, value,
                      f"{what}: the environments would take ~{need:.3g} bytes of memory, more than "
                      f"the limit of {LIMITS['bytes']:.3g} (dipc.sim.LIMITS['bytes'])")


def _integer(name, v, least) -> int:
    if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < least:
        raise field_error(ConfigError, name, v, f"an integer ≥ {least}")
    return int(v)


def _vector(name, v, n, rule, ok) -> tuple:
    if isinstance(v, numbers.Real) and not isinstance(v, bool):
        v = (v,) * n
    vals = tuple(v) if isinstance(v, (tuple, list, np.ndarray)) else ()
    if len(vals) != n or any(isinstance(x, bool) or not isinstance(x, numbers.Real)
                             or math.isnan(x) or not ok(float(x)) for x in vals):
        raise field_error(ConfigError, name, v, rule)
    return tuple(float(x) for x in vals)
