"""The limits and checks of a run that every face shares (single runs, batches, scenarios,
environments): the largest run (:data:`LIMITS`), its duration and size, the substeps' default,
the measurement noise's draw and the pushes as the loop's rows. :mod:`dipc.sim` re-exports
them; :mod:`dipc.sim.runs` reads them here, below both."""

from __future__ import annotations

import math
import numbers

import numpy as np

from ..errors import ConfigError, field_error

MAX_STEP = 1e-3
"""The default largest RK4 step [s]: ``SimConfig.substeps`` is chosen to keep the step below it."""

LIMITS = {
    "rk4_steps": 10**9,       # RK4 steps of one run, samples × substeps (~2-3 min compiled)
    "python_samples": 5 * 10**6,  # controller calls of one run on the Python engine or solve_ivp
    "bytes": 2 * 10**9,       # memory one call allocates: the record (and the noise) of its runs
}
"""The most work and memory one run (or one :func:`dipc.simulate_many` call, for memory) may
take. A run beyond them is refused before it starts, with the estimate in the message
(docs/usage.md, "Limits"). Memory is estimated from the bytes per sample below."""

#: memory of one recorded sample as arrays [B]: t, the six states, the two inputs, the mode
SAMPLE_BYTES = 80
#: the same on the Python engine, whose record is lists of Python floats before it is arrays
PYTHON_SAMPLE_BYTES = 512
#: memory of one sample of sensor noise [B] (six floats)
NOISE_BYTES = 48


def _auto_substeps(control_rate: float) -> int:
    return max(1, math.ceil(1.0 / (MAX_STEP * control_rate) - 1e-9))


def check_duration(duration, control_rate: float | None = None) -> float:
    """A run's duration [s] as a float: a finite number > 0 and, given the control rate [Hz], of
    at least one control period."""
    if isinstance(duration, (bool, str, bytes)) or not isinstance(duration, numbers.Real):
        raise field_error(ConfigError, "duration", duration, "a number of seconds")
    d = float(duration)
    if not math.isfinite(d) or d <= 0:
        raise field_error(ConfigError, "duration", duration, "a finite number of seconds > 0")
    if control_rate is not None and d * control_rate < 1.0 - 1e-9:
        raise field_error(ConfigError, "duration", duration,
                          f"at least one control period, {1.0 / control_rate:g} s at "
                          f"{control_rate:g} Hz (a shorter run has no control sample after the start)")
    return d


def rig_rk4_per_sample(config) -> tuple[int, int]:
    """The RK4 steps, per substep of the plant, that a rig's estimator adds to each sample:
    (1 for the observer's model step, else 0; the prediction's roll-forward over the delay
    and the computation delay, else 0) — work that LIMITS['rk4_steps'] counts too."""
    rig = getattr(config, "rig", None)
    if rig is None:
        return 0, 0
    ahead = getattr(config, "delay", 0) + rig.compute_delay if rig.predict else 0
    return int(rig.estimator == "observer"), int(ahead)


def check_run_size(duration, config, engine: str = "compiled", sim_prefix: str = "",
                   recorded: bool = True) -> int:
    """Refuse a run beyond :data:`LIMITS` before it starts; returns its number of control periods.
    ``config`` a :class:`~dipc.sim.SimConfig` or :class:`~dipc.sim.runs.RunSettings`.

    The message names the setting to change (``sim_prefix`` goes before the SimConfig fields,
    e.g. ``"sim."`` in a scenario) with the largest value that fits, and the estimate.
    ``recorded=False`` leaves out the memory of the record (a batch that keeps metrics only)."""
    d = check_duration(duration, config.control_rate)
    rate, sub = config.control_rate, config.substeps
    nf = d * rate           # a float: d·rate may pass the float range (1e308 Hz), an int can't
    model, ahead = rig_rk4_per_sample(config)
    per = sub * (1 + model + ahead)     # the plant's RK4 steps and the estimator's
    run = f"{d:g} s at {rate:g} Hz"

    def g(x: float) -> str:
        return f"{x:.3g}" if math.isfinite(x) else "over 1.8e+308"

    def refuse(per_sample: float, key: str, what: str):
        # the work grows as d·rate·per_sample: the largest duration and rate that fit, each
        # divided out without forming the (perhaps infinite) product
        most_d, most_rate = LIMITS[key] / (rate * per_sample), LIMITS[key] / (d * per_sample)
        tail = (f": the run would take {what}, more than the limit of {LIMITS[key]:.3g} "
                f"(dipc.sim.LIMITS[{key!r}])")
        if key == "rk4_steps" and ahead > 1 + model and nf * sub * (2 + 2 * model) <= LIMITS[key]:
            dc = config.rig.compute_delay
            return field_error(ConfigError, "rig.compute_delay", dc,
                               f"≤ {max(0, int(LIMITS[key] / (nf * sub)) - 1 - model - (ahead - dc))} "
                               f"for {run}{tail}")
        if key == "rk4_steps" and sub > _auto_substeps(rate) and nf * _auto_substeps(rate) <= LIMITS[key]:
            return field_error(ConfigError, sim_prefix + "substeps", sub,
                               f"≤ {max(1, int(LIMITS[key] / nf))} for {run}{tail}")
        if most_d >= 1.0:
            more = " (or raise record_every)" if key == "bytes" and recorded else ""
            return field_error(ConfigError, "duration", duration,
                               f"≤ {most_d:.4g} s at {rate:g} Hz{more}{tail}")
        return field_error(ConfigError, sim_prefix + "control_rate", rate,
                           f"≤ {most_rate:.4g} Hz for a {d:g} s run{tail}")

    if nf * per > LIMITS["rk4_steps"]:
        each = f"{sub} substeps" if per == sub else (
            f"{per} RK4 steps each: {sub} substeps, the observer's {sub * model} and the "
            f"prediction's {sub * ahead} over delay + compute_delay")
        raise refuse(per, "rk4_steps", f"{g(nf * per)} RK4 steps ({g(nf + 1)} samples × {each})")
    if engine != "compiled" and nf + 1 > LIMITS["python_samples"]:
        raise refuse(1.0, "python_samples", f"{g(nf + 1)} controller calls on the {engine} engine")
    n = int(round(nf))
    rows = n // config.record_every + 2 if recorded else 0
    noisy = any(v > 0 for v in (getattr(config, "noise_std", None) or ()))
    # the compiled loop writes into buffers and returns trimmed copies of them: twice the record
    per_row = 2 * SAMPLE_BYTES if engine == "compiled" else PYTHON_SAMPLE_BYTES
    nbytes = rows * per_row + (n + 1) * NOISE_BYTES * noisy
    if nbytes > LIMITS["bytes"]:
        parts = [f"{rows:.3g} recorded samples"] * recorded + [f"sensor noise for {n + 1:.3g} samples"] * noisy
        raise refuse(nbytes / (n + 1), "bytes", f"~{nbytes:.3g} bytes of memory ({' and '.join(parts)})")
    return n


def draw_noise_std(noise_std, n_samples: int, rng: np.random.Generator | None) -> np.ndarray:
    """Measurement noise of σ ``noise_std`` (one per state entry) for ``n_samples`` samples,
    (n, states), or (0, states) when there is none."""
    std = np.asarray(noise_std, dtype=float)
    if not np.any(std > 0):
        return np.zeros((0, std.shape[0]))
    if not isinstance(rng, np.random.Generator):
        raise field_error(ConfigError, "rng", rng, "a numpy.random.Generator when noise_std > 0")
    return rng.standard_normal((n_samples, std.shape[0])) * std


def _kick_rows(kicks: dict, n: int) -> np.ndarray:
    """{sample: increments} as the loop's push rows (sample index, n increments), sorted."""
    rows = [[k, *kicks[k]] for k in sorted(kicks)]
    return np.array(rows, dtype=float).reshape(len(kicks), 1 + n)


def push_rows(pushes, runs: int, n: int, dt) -> np.ndarray | None:
    """The pushes of a batch as a (runs, P, 1 + n) array for the loop (unused rows: sample
    index −1): ``pushes`` one list of (time [s], n state increments) for every run, or a list
    of such lists, one per run; ``dt`` the control period of each run (a number or one per
    run). None: no pushes."""
    if pushes is None or len(pushes) == 0:
        return None
    first = pushes[0]
    per_run = isinstance(first, (list, tuple)) and (len(first) == 0 or isinstance(
        first[0], (list, tuple, np.ndarray)) and len(first[0]) == 2 and np.ndim(first[0][1]) == 1)
    lists = list(pushes) if per_run else [pushes] * runs
    if len(lists) != runs:
        raise field_error(ConfigError, "pushes", f"{len(lists)} lists", f"one list for all runs or {runs}")
    dts = np.broadcast_to(np.asarray(dt, dtype=float), (runs,))
    kicks = []
    for i, lst in enumerate(lists):
        try:
            kicks.append(_check_pushes(lst, float(dts[i]), n))
        except ConfigError as exc:
            raise ConfigError(f"{exc} (run {i})" if per_run else str(exc)) from None
    p = max(len(k) for k in kicks)
    out = np.full((runs, p, 1 + n), -1.0)
    for i, k in enumerate(kicks):
        if k:
            out[i, p - len(k):] = _kick_rows(k, n)   # (the unused rows first: sorted)
    return out if p else None


def _check_pushes(pushes, dt, n: int = 6) -> dict[int, np.ndarray]:
    kicks: dict[int, np.ndarray] = {}
    for i, item in enumerate(pushes or ()):
        try:
            when, delta = item
            if isinstance(when, (bool, str, bytes)):
                raise TypeError
            when = float(when)
            d = np.asarray(delta, dtype=np.float64)
        except (TypeError, ValueError):
            raise field_error(ConfigError, f"pushes[{i}]", item, f"a pair (time [s], {n} state increments)") from None
        if not math.isfinite(when) or when < 0 or d.shape != (n,) or not np.all(np.isfinite(d)):
            raise field_error(ConfigError, f"pushes[{i}]", item, f"a pair (time ≥ 0 s, {n} finite state increments)")
        k = int(math.ceil(when / dt - 1e-9))
        kicks[k] = kicks.get(k, np.zeros(n)) + d
    return kicks


def disturbance_rows(disturbance, runs: int, plant) -> np.ndarray | None:
    """External torques as the loop's array (runs, steps, inputs), or None for none.

    ``disturbance``: a (steps, coordinates) array of generalized forces [N or N·m], one row per
    control step (row k acts over the step from sample k to k + 1, held, after the input limit
    and the actuators: not limited; no row: none), for every run, or a (runs, steps,
    coordinates) array, one per run. The plant's actuation B decides what acts: coordinate c's
    force reaches the plant only when an input drives c, so **a passive joint's entry has no
    effect** (DFKI's rule: their plant multiplies every torque by B, a perturbation's too)."""
    if disturbance is None:
        return None
    nq, act = plant.n_state // 2, [int(e) // 2 for e in plant.actuated]
    try:
        d = np.asarray(disturbance, dtype=float)
    except (TypeError, ValueError):
        d = None
    shapes = f"(steps, {nq}) or ({runs}, steps, {nq}) finite numbers, one column per coordinate"
    if d is None or d.ndim not in (2, 3) or d.shape[-1] != nq or (
            d.ndim == 3 and d.shape[0] != runs) or not np.all(np.isfinite(d)):
        got = "not numbers" if d is None else f"shape {d.shape}"
        raise field_error(ConfigError, "disturbance", got, shapes)
    d = np.broadcast_to(d, (runs,) + d.shape[-2:])
    return np.ascontiguousarray(d[:, :, act]) if d.shape[1] else None
