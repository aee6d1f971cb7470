"""Many closed-loop runs at once on the compiled path: :func:`simulate_many`.

The runs are spread over the cores with numba's ``prange``; each one is the very loop that
:func:`dipc.simulate` compiles (``_sim_core.run_supervised``), so a batch run and a single run
from the same start give the same metrics. Only per-run metrics are kept unless trajectories
are asked for, so memory stays bounded (about 1 kB per run).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from . import _control_core as cc
from . import _sim_core as sc
from ._jit import njit, prange
from ._physics import D2, FAST, L1, M2, G
from .control import SwingUpConfig, SwingUpController
from .errors import ConfigError, StateError, field_error
from .params import PAPER, PARAM_FIELDS, Params
from .sim import (
    LIMITS,
    NOISE_BYTES,
    SAMPLE_BYTES,
    SimConfig,
    check_duration,
    check_run_size,
    warn_if_degrees,
)

_CFG_FIELDS = {f.name for f in dataclasses.fields(SwingUpConfig)}
_SIM_FIELDS = {f.name for f in dataclasses.fields(SimConfig)} - {"record_every"}
_PLANT_FIELDS = {"plant_" + f for f in PARAM_FIELDS}

#: the metric keys returned by simulate_many (NaN for a time that never came)
METRIC_KEYS = ("success", "t_pump_end", "t_balance", "maneuvers", "drains", "max_abs_u1",
               "max_abs_u2", "max_abs_x", "max_abs_x_before_balance", "final_state", "E2T",
               "stop_reason", "t_end", "n_lost", "energy_spent")


@njit(parallel=True, **FAST)
def _run_batch(p_plant, p_ctrl, cfg, kk, pp, x0, n_steps, dt, substeps, u1_max, u2_max, rail,
               th1_lo, th1_hi, noise_std, delay, seeds, record_every, out_t, out_s, out_u,
               out_m, metrics):
    n = x0.shape[0]
    for i in prange(n):
        # private copies of the run's arrays: the loop passes them to the kernels every sample,
        # and slices of the shared batch arrays would share one reference count across threads
        # (an atomic counter bouncing between cores)
        pl = p_plant[i].copy()
        pc = p_ctrl[i].copy()
        cf = cfg[i].copy()
        k_i = kk[i].copy()
        p_i = pp[i].copy()
        cs = np.empty(cc.N_STATE)
        cc.reset_memory(cf, cs)
        any_noise = False
        for j in range(6):
            if noise_std[i, j] > 0.0:
                any_noise = True
        if any_noise:
            # numba keeps one legacy RNG per thread; seeding it per run (seeds drawn from a
            # numpy Generator) makes every run reproducible whatever thread runs it
            np.random.seed(seeds[i])  # noqa: NPY002
            noise = np.empty((n_steps[i] + 1, 6))
            for k in range(n_steps[i] + 1):
                for j in range(6):
                    noise[k, j] = np.random.standard_normal() * noise_std[i, j]  # noqa: NPY002
        else:
            noise = np.zeros((0, 6))
        sc.run_supervised(pl, pc, cf, k_i, p_i, cs, x0[i], n_steps[i],
                          dt[i], substeps[i], u1_max[i], u2_max[i], rail[i], th1_lo[i],
                          th1_hi[i], noise, delay[i], record_every, out_t[i], out_s[i],
                          out_u[i], out_m[i], metrics[i])


def _per_run(name, value, n):
    """A scalar, or a sequence of length n, as a list of n values."""
    if isinstance(value, (str, bytes, Params)) or np.ndim(value) == 0:
        return [value] * n
    if name in ("noise_std", "lqr_q", "lqr_r", "th1_limits"):
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise field_error(ConfigError, name, value, "numbers") from None
        width = {"noise_std": 6, "lqr_q": 6, "lqr_r": 2, "th1_limits": 2}[name]
        if arr.shape == (width,):
            return [tuple(arr)] * n
        if arr.shape == (n, width):
            return [tuple(r) for r in arr]
        raise field_error(ConfigError, name, f"shape {arr.shape}", f"shape ({width},) or ({n}, {width})")
    vals = list(value)
    if len(vals) != n:
        raise field_error(ConfigError, name, f"{len(vals)} values", f"one value or {n} (one per run)")
    return vals


def simulate_many(initial_states, duration: float = 8.0, *, params: Params | Sequence[Params] = PAPER,
                  plant: Params | Sequence[Params] | None = None, seed: int | None = None,
                  trajectories: int | None = None, threads: int | None = None,
                  **overrides) -> dict[str, np.ndarray]:
    """Run the full swing-up from each row of ``initial_states`` (n, 6); per-run metrics out.

    ``params`` is the model the controllers are designed with (one, or one per run); ``plant``
    the simulated plant (default: the same), which gives model-mismatch studies. ``overrides``
    are fields of :class:`~dipc.control.SwingUpConfig` (``k1``, ``k3``, ``alpha``, …), of
    :class:`~dipc.sim.SimConfig` (``control_rate``, ``u1_max``, ``u2_max``, ``rail``,
    ``noise_std``, ``delay``, …) or ``plant_<field>`` (e.g. ``plant_m2``) to change one plant
    parameter; each a scalar or one value per run. The defaults are those of ``dipc simulate``.

    Noise is drawn per run from a seed that ``numpy.random.default_rng(seed)`` draws, so a batch
    is reproducible. ``trajectories=k`` also returns every k-th sample of each run (``t``,
    ``states``, ``inputs``, ``modes``; NaN-padded after an early stop). ``threads`` caps numba's
    thread count for this call.

    Returns a dict of arrays with the keys of :data:`METRIC_KEYS` (``success`` bool,
    ``maneuvers`` int, ``final_state`` (n, 6), ``stop_reason`` str; NaN for a time that never came;
    ``energy_spent`` [J] as :func:`dipc.metrics.energy_spent`, accumulated inside the loop).
    """
    try:
        x0 = np.asarray(initial_states, dtype=np.float64)
    except (TypeError, ValueError):
        raise field_error(StateError, "initial_states", initial_states, "an (n, 6) array of numbers") from None
    if x0.ndim == 1 and x0.shape == (6,):
        x0 = x0[None, :]
    if x0.ndim != 2 or x0.shape[1] != 6:
        raise field_error(StateError, "initial_states", f"shape {x0.shape}", "an (n, 6) array")
    if not np.all(np.isfinite(x0)):
        bad = int(np.argwhere(~np.isfinite(x0))[0][0])
        raise field_error(StateError, f"initial_states[{bad}]", x0[bad].tolist(), "finite")
    n = x0.shape[0]
    # every argument is checked before any design or run (each is cheap to check)
    check_duration(duration)  # a finite number > 0 (at least one period: checked per rate)
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
        raise field_error(ConfigError, "seed", seed, "None or an integer ≥ 0")
    if trajectories is not None and (isinstance(trajectories, bool) or not isinstance(trajectories, int)
                                     or trajectories < 1):
        raise field_error(ConfigError, "trajectories", trajectories, "None or an integer ≥ 1 (keep every k-th sample)")
    _check_threads(threads)
    warn_if_degrees(x0, "initial_states")
    unknown = sorted(set(overrides) - _CFG_FIELDS - _SIM_FIELDS - _PLANT_FIELDS)
    if unknown:
        import difflib

        near = difflib.get_close_matches(unknown[0], sorted(_CFG_FIELDS | _SIM_FIELDS | _PLANT_FIELDS), 1)
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        raise field_error(ConfigError, unknown[0], overrides[unknown[0]],
                          "a SwingUpConfig or SimConfig field or plant_<parameter>" + hint)
    ctrl_list = _per_run("params", params, n)
    plant_list = ctrl_list if plant is None else _per_run("plant", plant, n)
    cols = {k: _per_run(k, v, n) for k, v in overrides.items()}
    p_plant = np.empty((n, len(PARAM_FIELDS)))
    p_ctrl = np.empty((n, len(PARAM_FIELDS)))
    cfg = np.empty((n, cc.N_CFG))
    kk = np.empty((n, 2, 6))
    pp = np.empty((n, 6, 6))
    n_steps = np.empty(n, dtype=np.int64)
    dt = np.empty(n)
    substeps = np.empty(n, dtype=np.int64)
    lim = np.empty((n, 5))
    noise_std = np.empty((n, 6))
    delay = np.empty(n, dtype=np.int64)
    designs: dict = {}
    sims: dict = {}     # one SimConfig (validated once) per distinct combination of its overrides
    plants: dict = {}   # one parameter array per distinct plant
    for i in range(n):
        ck = {k: v[i] for k, v in cols.items() if k in _CFG_FIELDS}
        sk = {k: v[i] for k, v in cols.items() if k in _SIM_FIELDS}
        pk = {k[6:]: v[i] for k, v in cols.items() if k in _PLANT_FIELDS}
        cp = ctrl_list[i]
        if not isinstance(cp, Params):
            raise field_error(ConfigError, "params", type(cp).__name__, "a dipc.Params (or one per run)")
        pl = plant_list[i]
        if not isinstance(pl, Params):
            raise field_error(ConfigError, "plant", type(pl).__name__, "a dipc.Params (or one per run)")
        if pk:
            pl = pl.replace(**pk)
        skey = tuple(sorted(sk.items()))
        simc = sims.get(skey)
        if simc is None:
            simc = sims[skey] = SimConfig(**sk)
            check_run_size(duration, simc, recorded=False)  # before its controller is designed
        key = (cp, tuple(sorted(ck.items())), simc.control_rate)
        ctrl = designs.get(key)
        if ctrl is None:
            ctrl = SwingUpController(cp, SwingUpConfig(**ck), control_rate=simc.control_rate)
            designs[key] = ctrl
        arr = plants.get(pl)
        if arr is None:
            arr = plants[pl] = pl.as_array()
        p_plant[i] = arr
        p_ctrl[i] = ctrl._p
        cfg[i] = ctrl.cfg
        kk[i] = ctrl.K
        pp[i] = ctrl.P
        n_steps[i] = int(round(float(duration) * simc.control_rate))
        dt[i] = simc.dt
        substeps[i] = simc.substeps
        lim[i] = (simc.u1_max, simc.u2_max, simc.rail, simc.th1_limits[0], simc.th1_limits[1])
        noise_std[i] = simc.noise_std
        delay[i] = simc.delay
    _check_batch_memory(n, n_steps, duration, trajectories, noise_std, threads)
    seeds = np.random.default_rng(seed).integers(0, 2**31 - 1, size=n, dtype=np.int64)
    if trajectories is not None:
        rows = int(n_steps.max()) // trajectories + 2
        out_t = np.full((n, rows), np.nan)
        out_s = np.full((n, rows, 6), np.nan)
        out_u = np.full((n, rows, 2), np.nan)
        out_m = np.full((n, rows), -1, dtype=np.int64)
        every = trajectories
    else:
        out_t = np.empty((n, 0))
        out_s = np.empty((n, 0, 6))
        out_u = np.empty((n, 0, 2))
        out_m = np.empty((n, 0), dtype=np.int64)
        every = 1
    metrics = np.empty((n, sc.N_METRICS))
    _call_threaded(threads, _run_batch, p_plant, p_ctrl, cfg, kk, pp, x0, n_steps, dt, substeps,
                   lim[:, 0].copy(), lim[:, 1].copy(), lim[:, 2].copy(), lim[:, 3].copy(),
                   lim[:, 4].copy(), noise_std, delay, seeds, every, out_t, out_s, out_u, out_m,
                   metrics)
    out = {
        "success": metrics[:, sc.MX_SUCCESS] > 0.5,
        "t_pump_end": metrics[:, sc.MX_T_PUMP_END].copy(),
        "t_balance": metrics[:, sc.MX_T_BALANCE].copy(),
        "maneuvers": metrics[:, sc.MX_MANEUVERS].astype(np.int64),
        "drains": metrics[:, sc.MX_DRAINS].astype(np.int64),
        "max_abs_u1": metrics[:, sc.MX_U1].copy(),
        "max_abs_u2": metrics[:, sc.MX_U2].copy(),
        "max_abs_x": metrics[:, sc.MX_X].copy(),
        "max_abs_x_before_balance": metrics[:, sc.MX_X_BEFORE].copy(),
        "final_state": metrics[:, sc.MX_F0:sc.MX_F5 + 1].copy(),
        # the controller's target E2T (from the model it was designed with), as
        # metrics.summary(traj, params) reports it; the plant may differ (model mismatch)
        "E2T": p_ctrl[:, M2] * p_ctrl[:, G] * (p_ctrl[:, L1] + p_ctrl[:, D2]),
        "stop_reason": np.array([sc.REASONS[int(r)] for r in metrics[:, sc.MX_REASON]]),
        "t_end": metrics[:, sc.MX_T_END].copy(),
        "n_lost": metrics[:, sc.MX_N_LOST].astype(np.int64),
        "energy_spent": metrics[:, sc.MX_WORK].copy(),
    }
    if trajectories is not None:
        out.update(t=out_t, states=out_s, inputs=out_u, modes=out_m)
    return out


def _check_threads(threads) -> None:
    if threads is None:
        return
    import numba

    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise field_error(ConfigError, "threads", threads, f"an integer from 1 to {numba.config.NUMBA_NUM_THREADS}")


def _check_batch_memory(n, n_steps, duration, trajectories, noise_std, threads) -> None:
    """The kept trajectories of all runs, and the noise of the runs in flight, within LIMITS."""
    import numba

    kept = n * (int(n_steps.max()) // trajectories + 2) * SAMPLE_BYTES if trajectories is not None else 0
    in_flight = min(n, threads or numba.get_num_threads())
    noise = in_flight * (int(n_steps.max()) + 1) * NOISE_BYTES if np.any(noise_std > 0) else 0
    if kept + noise > LIMITS["bytes"]:
        parts = [f"{n} trajectories kept every {trajectories} samples"] * bool(kept) \
            + [f"the sensor noise of {in_flight} runs in flight"] * bool(noise)
        what = (f"{' and '.join(parts)} need ~{kept + noise:.3g} bytes, more than the limit of "
                f"{LIMITS['bytes']:.3g} (dipc.sim.LIMITS['bytes'])")
        if kept:
            raise field_error(ConfigError, "trajectories", trajectories,
                              f"a larger k, or fewer runs or a shorter duration per call: {what}")
        raise field_error(ConfigError, "duration", duration,
                          f"shorter, or fewer threads: {what}")


def _call_threaded(threads, fn, *args):
    if threads is None:
        return fn(*args)
    import numba

    _check_threads(threads)
    old = numba.get_num_threads()
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    try:
        return fn(*args)
    finally:
        numba.set_num_threads(old)
