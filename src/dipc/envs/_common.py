"""What the single and the vector environments share: spaces, start states, the sensor's
random stream, the packed arrays of the compiled step (so both take the same draws in the same
order, and a vector environment's rows equal single environments with the same seeds)."""

from __future__ import annotations

import math
import numbers

import numpy as np

from ..errors import ConfigError, StateError, field_error
from .kernels import step_module
from .settings import EnvSettings


def observation_layout(plant) -> tuple[tuple[str, ...], list[str], np.ndarray]:
    """(names, units, high) of the observation: per coordinate, a position (the cart's x) or
    the sine and cosine of an angle, then every rate."""
    st = plant.state
    rows = []   # (name, unit, bound) of each entry
    for j in range(0, plant.n_state, 2):
        sym = st.symbols[j]
        rows += ([(f"sin {sym}", "1", 1.0), (f"cos {sym}", "1", 1.0)] if st.angles[j]
                 else [(sym, st.units[j], math.inf)])
    rows += [(st.symbols[j], st.units[j], math.inf) for j in range(1, plant.n_state, 2)]
    names, units, high = zip(*rows, strict=True)
    return names, list(units), np.array(high)


def centres(plant) -> dict[str, np.ndarray]:
    """The states the ``hanging`` and ``upright`` starts perturb: the plant at rest with every
    link hanging down (θ1 = −π/2, the rest 0), and its target."""
    down = np.zeros(plant.n_state)
    down[plant.state.angles.index(True)] = -0.5 * math.pi
    return {"hanging": down, "upright": np.array(plant.state.target, dtype=float)}


class Packed:
    """The compiled step's arrays for ``rows`` environments of one setting."""

    def __init__(self, settings: EnvSettings, rows: int):
        pl = settings.model
        n, m = pl.n_state, pl.n_input
        self.n, self.m, self.rows = n, m, rows
        self.n_obs = len(observation_layout(pl)[0])
        # the simulated plant's parameters (one row: every environment simulates the same plant)
        self.p = np.asarray(settings.params.as_array(), dtype=float).reshape(1, -1).copy()
        self.s = np.zeros((rows, n))
        mod = step_module(pl)
        lo, hi, _ = pl.box(settings.rail)
        self.spec = np.empty((5, n))   # its rows and the knobs' slots: the step's LO … K_U_MAX
        for row, values in ((mod.LO, lo), (mod.HI, hi), (mod.TARGET, pl.state.target),
                            (mod.TOL, pl.state.tol), (mod.ANGLE, pl.state.angles)):
            self.spec[row] = values
        self.knobs = np.empty(mod.K_U_MAX + m)
        for slot, v in ((mod.K_H, settings.dt / settings.substeps),
                        (mod.K_X_SCALE, settings.reward_x_scale),
                        (mod.K_RATE_SCALE, settings.reward_rate_scale),
                        (mod.K_MAX_TILT, settings.max_tilt), (mod.K_SUBSTEPS, settings.substeps),
                        (mod.K_DELAY, settings.delay), (mod.K_MAX_STEPS, settings.max_steps)):
            self.knobs[slot] = v
        self.knobs[mod.K_U_MAX:] = settings.u_max
        self.noise_std = np.array(settings.noise_std)
        self.noisy = bool(np.any(self.noise_std > 0))
        # the step's input: the actions, then the sensor's noise (no columns without noise)
        self.given = np.zeros((rows, m + (n if self.noisy else 0)))
        self.a, self.noise = self.given[:, :m], self.given[:, m:]
        self.hist = np.zeros((rows, settings.delay + 1, n))
        self.k = np.zeros(rows, dtype=np.int64)
        self.flags = np.zeros((4, rows), dtype=np.bool_)   # the step's F_DONE … F_OK
        self._done, self._f = mod.F_DONE, (mod.F_TERM, mod.F_TRUNC, mod.F_OK)
        self.u = np.zeros((rows, m))

    @property
    def done(self) -> np.ndarray:
        """Each row's episode ended at the last step (a view: writable)."""
        return self.flags[self._done]

    def outputs(self) -> tuple:
        """Fresh output arrays: observations, reward."""
        return np.empty((self.rows, self.n_obs)), np.empty(self.rows)

    def args(self, outputs) -> tuple:
        """The kernel's arguments, for ``outputs`` (the actions: in :attr:`a`)."""
        return (self.p, self.spec, self.knobs, self.s, self.given, self.hist, self.k,
                self.flags, *outputs, self.u)

    def flag(self, row: int) -> tuple[bool, bool, bool]:
        """Row ``row``'s (terminated, truncated, balanced) of the last step."""
        return tuple(bool(self.flags[c, row]) for c in self._f)

    def step(self, kernel, actions):
        """One call of ``kernel`` (``step_rows`` or ``step_batch``) on ``actions`` (rows ×
        inputs): fresh output arrays (obs, reward, terminated, truncated, balanced) and the
        number of episodes that ended (−1: an action was not finite, nothing was done)."""
        self.a[:] = actions
        flags = np.empty_like(self.flags)   # fresh flags: the done row carried over
        flags[self._done] = self.flags[self._done]
        self.flags = flags
        obs, reward = out = self.outputs()
        ended = kernel(*self.args(out))
        term, trunc, ok = (flags[c] for c in self._f)
        return obs, reward, term, trunc, ok, ended


def checked_actions(actions, shape: tuple, field: str) -> np.ndarray:
    """``actions`` as a C-contiguous float64 array of ``shape`` with finite entries, or one
    :class:`dipc.ConfigError` naming ``field``: checked before anything of the step happens,
    so a refused action draws no sensor noise and restarts nothing (the seeded episode goes
    on as if it had not been tried)."""
    try:
        a = np.asarray(actions)
        ok = a.dtype.kind in "fiu" and a.shape == shape
        a = np.ascontiguousarray(a, dtype=np.float64) if ok else a
    except (TypeError, ValueError):
        ok = False
    # (a sum that overflows is checked entry by entry)
    if not ok or not (math.isfinite(float(a.sum())) or bool(np.isfinite(a).all())):
        shown = actions if isinstance(actions, (str, bytes, numbers.Number)) or len(
            actions) <= 12 else f"a sequence of {len(actions)}"
        raise field_error(ConfigError, field, shown,
                          f"a finite {shape} array of numbers in [−1, 1] (the action space)"
                          if len(shape) > 1 else
                          f"{shape[0]} finite numbers in [−1, 1] (the action space)")
    return a


def noise_stream(rng: np.random.Generator) -> np.random.Generator:
    """The sensor's own generator, drawn from the environment's (so the sensor's draws never
    shift the start states' draws, whatever the vector environment pre-draws)."""
    return np.random.default_rng(int(rng.integers(0, 2**63 - 1)))


def start_state(settings: EnvSettings, rng: np.random.Generator, options) -> np.ndarray:
    """A start state from ``options`` (``{"start": ..., "state": ...}``) or the settings.

    ``hanging``/``upright``: that state plus U(−w, w) on every entry (w = ``start_noise``);
    ``uniform``: every angle uniform in [−π, π), the cart uniform on the middle half of the rail
    (±0.25 m without one), every rate U(−w, w). ``state``: exactly this state.
    """
    pl = settings.model
    n = pl.n_state
    opts = {} if options is None else options
    if not isinstance(opts, dict):
        raise field_error(ConfigError, "options", opts, "a dict with 'start' and/or 'state'")
    if unknown := sorted(set(opts) - {"start", "state"}):
        raise field_error(ConfigError, f"options.{unknown[0]}", opts[unknown[0]], "'start' or 'state'")
    if opts.get("state") is not None:
        s = pl.check_state(opts["state"], "options.state")
        lo, hi, _ = settings.model.box(settings.rail)
        if np.any(s > hi) or np.any(s < lo):
            raise field_error(StateError, "options.state", s.tolist(),
                              f"a state on the rail (|x| ≤ {settings.rail:g} m)")
        return s.copy()
    kind = opts.get("start", settings.start)
    w = settings.start_noise
    if kind in ("hanging", "upright"):
        return centres(pl)[kind] + rng.uniform(-w, w, n)
    if kind == "uniform":
        s = rng.uniform(-w, w, n)
        half = 0.5 * settings.rail if math.isfinite(settings.rail) else 0.25
        for j in range(0, n, 2):
            s[j] = rng.uniform(-math.pi, math.pi) if pl.state.angles[j] else rng.uniform(-half, half)
        return s
    raise field_error(ConfigError, "options.start", kind, "'hanging', 'upright' or 'uniform'")
