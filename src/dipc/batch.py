"""Many closed-loop runs at once on the compiled path: :func:`simulate_many`.

The runs are spread over the cores with numba's ``prange``; each one is the very loop that
:func:`dipc.simulate` compiles (the one closed loop of :mod:`dipc.loop`), so a batch run and a single run
from the same start give the same metrics. Only per-run metrics are kept unless trajectories
are asked for, so memory stays bounded (about 1 kB per run).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from . import loop
from ._physics import D2, L1, M2, G
from ._threads import call_threaded as _call_threaded
from ._threads import check_threads as _check_threads
from .control import SwingUpConfig, SwingUpController
from .controllers import _albahkali_kernels as ak
from .core.registry import plant as registered_plant
from .errors import ConfigError, StateError, field_error
from .params import PAPER, PARAM_FIELDS, Params
from .sim import (
    LIMITS,
    NOISE_BYTES,
    SAMPLE_BYTES,
    SimConfig,
    check_duration,
    check_run_size,
    push_rows,
    warn_if_degrees,
)

_CFG_FIELDS = {f.name for f in dataclasses.fields(SwingUpConfig)}
_SIM_FIELDS = {f.name for f in dataclasses.fields(SimConfig)} - {"record_every"}
_PLANT_FIELDS = {"plant_" + f for f in PARAM_FIELDS}

#: the metric keys returned by simulate_many (NaN for a time that never came)
METRIC_KEYS = ("success", "t_pump_end", "t_balance", "maneuvers", "drains", "max_abs_u1",
               "max_abs_u2", "max_abs_x", "max_abs_x_before_balance", "final_state", "E2T",
               "stop_reason", "t_end", "n_lost", "energy_spent")


def _per_run(name, value, n):
    """A scalar, or a sequence of length n, as a list of n values."""
    if isinstance(value, (str, bytes, Params)) or np.ndim(value) == 0:
        return [value] * n
    if name in ("noise_std", "lqr_q", "lqr_r", "th1_limits", "friction_cart", "friction_joint1"):
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise field_error(ConfigError, name, value, "numbers") from None
        width = {"noise_std": 6, "lqr_q": 6, "lqr_r": 2, "th1_limits": 2, "friction_cart": 2,
                 "friction_joint1": 2}[name]
        if arr.shape == (width,):
            return [tuple(arr)] * n
        if arr.shape == (n, width):
            return [tuple(r) for r in arr]
        raise field_error(ConfigError, name, f"shape {arr.shape}", f"shape ({width},) or ({n}, {width})")
    vals = list(value)
    if len(vals) != n:
        raise field_error(ConfigError, name, f"{len(vals)} values", f"one value or {n} (one per run)")
    return vals


def _all_same(values: list) -> bool:
    """Whether every entry of ``values`` equals the first (False for entries that do not
    compare to one truth value, such as arrays)."""
    try:
        return len(values) == 0 or values.count(values[0]) == len(values)
    except (TypeError, ValueError):
        return False


def simulate_many(initial_states, duration: float = 8.0, *, params: Params | Sequence[Params] = PAPER,
                  plant: Params | Sequence[Params] | str | None = None, seed: int | None = None,
                  trajectories: int | None = None, threads: int | None = None,
                  controller: str | None = None, profile: str | None = None, pushes=None,
                  **overrides) -> dict[str, np.ndarray]:
    """Run the full swing-up from each row of ``initial_states`` (n, 6); per-run metrics out.

    ``profile`` (a box name such as ``"realistic"``, or a box file) applies a box's limits,
    rig and controller settings first; ``overrides`` change them again. ``pushes``: a list of
    (time [s], 6 state increments) for every run, or one such list per run.

    ``plant="pendubot"`` (a registry name) and/or ``controller="lqr"`` run any compiled
    controller of the registry on any plant instead (see :func:`simulate_many_generic`).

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
    if profile is not None and profile != "":
        overrides = _with_profile(profile, len(np.atleast_2d(np.asarray(initial_states, dtype=object))),
                                  overrides)
    if isinstance(plant, str) or controller is not None:
        if not isinstance(controller, (str, type(None))):
            return simulate_many_generic(initial_states, duration, plant=plant or "dipc",
                                         controller=controller, seed=seed, pushes=pushes,
                                         trajectories=trajectories, threads=threads, **overrides)
        if isinstance(plant, str) and plant == "dipc" and controller in (None, "albahkali"):
            plant = None  # the paper's pair: this function's own path, with every override
        else:
            return simulate_many_generic(initial_states, duration,
                                         plant="dipc" if plant is None else plant,
                                         controller=controller or "albahkali", seed=seed,
                                         pushes=pushes, trajectories=trajectories,
                                         threads=threads, **overrides)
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
    configs = np.empty((n, ak.LAYOUT.size))
    n_steps = np.empty(n, dtype=np.int64)
    dt = np.empty(n)
    substeps = np.empty(n, dtype=np.int64)
    lim = np.empty((n, 5))
    noise_std = np.empty((n, 6))
    delay = np.empty(n, dtype=np.int64)
    rig_of: list = [None] * n   # (rig, dt, substeps, delay) per run, when any run has a rig
    designs: dict = {}
    sims: dict = {}     # one SimConfig (validated once) per distinct combination of its overrides
    plants: dict = {}   # one parameter array per distinct plant
    # runs with the same model, plant and override values share everything below: group them
    # (one design, one validation, one row of values per group; a per-run pass over 100,000
    # runs took 3.6 s of Python)
    col_items = list(cols.items())
    groups: dict = {}
    if _all_same(list(map(id, ctrl_list))) and _all_same(list(map(id, plant_list))) and all(
            _all_same(v) for _, v in col_items):
        groups[None] = slice(None)   # every run alike
    for i in range(n if not groups else 0):
        sig = (id(ctrl_list[i]), id(plant_list[i]), *(v[i] for _, v in col_items))
        try:
            g = groups.get(sig)
        except TypeError:            # an unhashable override value (an array): a run alone
            sig, g = ("run", i), None
        if g is None:
            groups[sig] = [i]
        else:
            g.append(i)
    first = None
    for idx in groups.values():
        i = 0 if isinstance(idx, slice) else idx[0]
        ck = {k: v[i] for k, v in col_items if k in _CFG_FIELDS}
        sk = {k: v[i] for k, v in col_items if k in _SIM_FIELDS}
        pk = {k[6:]: v[i] for k, v in col_items if k in _PLANT_FIELDS}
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
        if first is None:
            first = ctrl     # run 0's (its group comes first)
        p_plant[idx] = arr
        p_ctrl[idx] = ctrl._p
        configs[idx] = ctrl.compiled().config  # packed once per design
        n_steps[idx] = int(round(float(duration) * simc.control_rate))
        dt[idx] = simc.dt
        substeps[idx] = simc.substeps
        lim[idx] = (simc.u1_max, simc.u2_max, simc.rail, simc.th1_limits[0], simc.th1_limits[1])
        noise_std[idx] = simc.noise_std
        delay[idx] = simc.delay
        if simc.rig is not None:
            if simc.rig.model_error > 0 and plant_list[i] != cp:
                raise field_error(ConfigError, "rig.model_error", simc.rig.model_error,
                                  "0 when the simulated plant is given (the error is drawn about "
                                  "the model; plant_<field> values are kept)")
            for r_ in (range(n) if isinstance(idx, slice) else idx):
                rig_of[r_] = (simc.rig, simc.dt, simc.substeps, simc.delay, pk, simc.noise_std)
    _check_batch_memory(n, n_steps, duration, trajectories, noise_std, threads)
    seeds = np.random.default_rng(seed).integers(0, 2**31 - 1, size=n, dtype=np.int64)
    if trajectories is not None:
        if isinstance(trajectories, bool) or not isinstance(trajectories, int) or trajectories < 1:
            raise field_error(ConfigError, "trajectories", trajectories, "None or an integer ≥ 1 (keep every k-th sample)")
    dipc_plant = registered_plant("dipc")
    lo = np.empty((n, 6))
    hi = np.empty((n, 6))
    why = None
    # one box per distinct set of limits (rail, joint 1's two limits)
    trip = lim[:, 2:5]
    keys = [tuple(trip[0])] if (trip == trip[0]).all() else sorted(set(map(tuple, trip.tolist())))
    for rail, th_lo, th_hi in keys:
        b_lo, b_hi, why = dipc_plant.box(float(rail), {"joint1": (float(th_lo), float(th_hi))})
        rows = slice(None) if len(keys) == 1 else (trip == (rail, th_lo, th_hi)).all(axis=1)
        lo[rows], hi[rows] = b_lo, b_hi
    kernels = first.compiled()
    rig_kw = {}
    kicks = push_rows(pushes, n, 6, dt)
    if kicks is not None:
        rig_kw["pushes"] = kicks
    if any(r_ is not None for r_ in rig_of):
        p_plant, rig_kw = _rig_batch(dipc_plant, rig_of, ctrl_list, p_plant, p_ctrl, seed)
    r = _call_threaded(threads, loop.run_batch, dipc_plant, p_plant, kernels, configs, x0,
                       n_steps, dt, substeps, lim[:, :2].copy(), lo, hi, why, noise_std, seeds,
                       delay, trajectories, **rig_kw)
    cm = r["controller"]
    out = {
        "success": r["success"],
        "t_pump_end": cm["t_pump_end"],
        "t_balance": r["t_catch"],
        "maneuvers": cm["maneuvers"].astype(np.int64),
        "drains": cm["drains"].astype(np.int64),
        "max_abs_u1": r["peak_u"][:, 0].copy(),
        "max_abs_u2": r["peak_u"][:, 1].copy(),
        "max_abs_x": r["peak_s"][:, 0].copy(),
        "max_abs_x_before_balance": r["peak_before"][:, 0].copy(),
        "final_state": r["final"],
        # the controller's target E2T (from the model it was designed with), as
        # metrics.summary(traj, params) reports it; the plant may differ (model mismatch)
        "E2T": p_ctrl[:, M2] * p_ctrl[:, G] * (p_ctrl[:, L1] + p_ctrl[:, D2]),
        "stop_reason": np.array([loop.REASONS[int(c)] for c in r["reason"]]),
        "t_end": r["t_end"],
        "n_lost": cm["n_lost"].astype(np.int64),
        "energy_spent": r["work"],
    }
    if trajectories is not None:
        out.update(t=r["t"], states=r["states"], inputs=r["inputs"], modes=r["modes"])
    return out


def _with_profile(profile, n: int, overrides: dict) -> dict:
    """``overrides`` on top of a profile (a box name or file), or of one profile per run (a
    list; '' for none): the boxes' limits, rigs and controller settings as per-run values,
    a key no box of a run sets at its default; an override given explicitly wins."""
    from .boxes import load as load_box

    if isinstance(profile, str):
        return {**load_box(profile, "profile").batch_overrides(), **overrides}
    names = list(profile)
    if len(names) != n or not all(isinstance(p, str) for p in names):
        raise field_error(ConfigError, "profile", f"{len(names)} values",
                          f"a box name, or {n} (one per run; '' for none)")
    boxes = {p: load_box(p, "profile").batch_overrides() for p in dict.fromkeys(names) if p}
    keys = {k for b in boxes.values() for k in b} - set(overrides)
    cfg, sim = SwingUpConfig(), SimConfig()

    def default(k):
        return getattr(cfg, k) if k in _CFG_FIELDS else getattr(sim, k)

    out = {k: [boxes[p].get(k, default(k)) if p else default(k) for p in names] for k in keys}
    return {**out, **overrides}


def _rig_batch(plant, rig_of, models, p_plant, p_ctrl, seed):
    """The rig's rows of a batch (configurations, the estimators' models = the controllers',
    the actuators' noise σ) and the simulated plants with each run's model error, drawn in run
    order from a generator of its own seeded by ``seed`` (the noise seeds are not moved)."""
    from .rig import Rig
    from .runs import model_error_rows

    cache: dict = {}
    rc, un, frac, fixed = [], [], np.zeros(len(rig_of)), []
    for i, item in enumerate(rig_of):
        rig, dt_, sub, d, pk, ns = item if item is not None else (Rig(), 1e-3, 1, 0, {}, None)
        fixed.append(pk)
        key = (rig, dt_, sub, d, ns)
        if key not in cache:
            cache[key] = (rig.check_for(plant).config(plant, dt_, sub, d, ns), rig.input_noise(plant))
        rc.append(cache[key][0])
        un.append(cache[key][1])
        frac[i] = rig.model_error
    rng = np.random.default_rng(None if seed is None else [seed, 1])
    p_plant = model_error_rows(p_plant, models, frac, rng, fixed)
    return p_plant, {"rigs": np.stack(rc), "model_rows": p_ctrl,
                     "input_noise_std": np.stack(un)}


def simulate_many_generic(initial_states, duration: float = 8.0, **kw) -> dict[str, np.ndarray]:
    """Any compiled controller of the registry on any plant: :func:`dipc.runs.simulate_many_plant`
    (the name this function had first)."""
    from .runs import simulate_many_plant

    return simulate_many_plant(initial_states, duration, **kw)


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
