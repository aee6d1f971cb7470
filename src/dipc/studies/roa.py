"""Region of attraction of the LQR catch: the largest level set V(e) = eᵀ·P·e ≤ c that
simulation confirms.

For each *variant* (continuous or discrete LQR design, with or without input limits, …) the
level c is found by bisection (geometric, between ``level_min`` and ``level_max``): a level is
confirmed when every sampled state ON the boundary eᵀ·P·e = c and every sampled state INSIDE it
is brought to the upright by the LQR alone (no supervisor) within the study's duration, without
leaving the rail and, if ``stay_below`` is set, without V ever exceeding it (the supervisor
gives up the catch above ``lost_level``).

Boundary states are e = √c · L⁻ᵀ·w with P = L·Lᵀ and w uniform on the unit sphere; inside states
scale them by U^(1/6) (uniform in the ellipsoid's volume). The same directions are used at every
level and for every variant (common random numbers), so the levels compare like with like.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from .. import _sim_core as sc
from .. import loop
from .._util.threads import call_threaded
from ..control import lqr_design
from ..core.registry import plant as registered
from ..errors import ConfigError
from ..model import STATE_NAMES as STATE
from ..model import UPRIGHT
from ..params import Params, preset
from ..sim import SimConfig
from .executors import Executor, LocalExecutor
from .result import StudyResult, _Progress
from .runner import _LOCK
from .sampling import check_size
from .spec import StudySpec
from .store import StudyStore, write_text_atomic
from .summary import write_roa_report

#: lqr_batch's limits (keyword arguments) and their defaults
LQR_LIMITS = {"u1_max": math.inf, "u2_max": math.inf, "rail": math.inf, "done_level": 1e-8,
              "abort_level": 1e4}


def lqr_batch(plant, K, P, initial_states, duration: float, control_rate: float = 1000.0,
              substeps: int | None = None, *, threads: int | None = None, **limits) -> dict:
    """LQR alone (u = −K·e, saturated, zero-order hold at ``control_rate``) from each start.

    ``substeps`` RK4 steps per control period; by default ``SimConfig``'s rule (step ≤ 1 ms).
    ``limits`` (keywords; :data:`LQR_LIMITS` their defaults): ``u1_max`` [N], ``u2_max``
    [N·m], ``rail`` [m], ``done_level`` and ``abort_level`` (of V).
    Returns ``converged`` (bool: V fell below ``done_level``, or balanced within the success
    tolerances at the end, without a limit stop), ``v_max``, ``v_end``, ``stop_reason``,
    ``t_end``, ``final_state``. A run stops as soon as V ≤ done_level (it is then deep in the
    linear region), or as a failure when V > abort_level (the pendulum has fallen or the cart
    runs away). The runs are the one compiled closed loop (:mod:`dipc.loop`) with the
    supervisor's catch watched by its cost-to-go (``controllers._albahkali_kernels.watch_*``).
    """
    from ..controllers._albahkali_kernels import compiled_watch

    unknown = sorted(set(limits) - set(LQR_LIMITS))
    if unknown:
        raise TypeError(f"lqr_batch() got an unexpected keyword argument {unknown[0]!r}")
    lim = {k: float(v) for k, v in {**LQR_LIMITS, **limits}.items()}
    if substeps is None:
        substeps = SimConfig(control_rate=control_rate).substeps
    x0 = np.ascontiguousarray(np.asarray(initial_states, dtype=np.float64).reshape(-1, 6))
    n = x0.shape[0]
    n_steps = int(round(float(duration) * float(control_rate)))
    dipc_plant = registered("dipc")
    watch = compiled_watch(K, P, lim["done_level"], lim["abort_level"])
    lo, hi, why = dipc_plant.box(lim["rail"])
    runs = loop.Batch(np.tile(plant.as_array(), (n, 1)), x0, np.full(n, n_steps, dtype=np.int64),
                      np.full(n, 1.0 / float(control_rate)), np.full(n, int(substeps), dtype=np.int64),
                      np.tile([lim["u1_max"], lim["u2_max"]], (n, 1)),
                      (np.tile(lo, (n, 1)), np.tile(hi, (n, 1)), why), np.zeros((n, 6)),
                      np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64))
    r = call_threaded(threads, loop.run_batch, dipc_plant, watch, np.tile(watch.config, (n, 1)),
                       runs)
    v_end = r["controller"]["v_end"]
    reason = r["reason"]
    ended = (reason == sc.R_DURATION) | (reason == loop.REASONS.index("controller_stop"))
    final = r["final"]
    balanced = np.array([bool(sc.is_balanced(*f)) for f in final])
    ok = (v_end <= lim["abort_level"]) & ended & ((v_end <= lim["done_level"]) | balanced)
    # a run the watch ended is, as far as the limits go, a run that lasted
    stop = np.where(ended, "duration", np.array([loop.REASONS[int(c)] for c in reason]))
    return {"converged": ok, "v_max": r["controller"]["v_max"], "v_end": v_end,
            "stop_reason": stop, "t_end": r["t_end"], "final_state": final}


def ellipsoid_directions(P, n_on: int, n_inside: int, rng: np.random.Generator):
    """Unit-level samples: (n_on + n_inside, 6) errors e with eᵀ·P·e = 1 (on) or ≤ 1 (inside),
    and the kind of each ('on' / 'inside')."""
    L = np.linalg.cholesky(P)
    w = rng.standard_normal((n_on + n_inside, 6))
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    e = np.linalg.solve(L.T, w.T).T
    r = np.ones(n_on + n_inside)
    r[n_on:] = rng.random(n_inside) ** (1.0 / 6.0)
    kinds = np.array(["on"] * n_on + ["inside"] * n_inside)
    return e * r[:, None], kinds


def run_roa_chunk(task: dict) -> dict:
    """One level of one variant (what an executor runs): ``task`` holds the plant's parameter
    values (``plant``) and :func:`lqr_batch`'s other arguments by name."""
    task = dict(task)
    with _LOCK:
        return lqr_batch(Params(*task.pop("plant")), **task)


class _Variant:
    def __init__(self, spec: StudySpec, index: int):
        v = spec.roa.variants[index]
        self.s = s = v.settings
        self.name = v.name
        self.index = index
        model = preset(s["model"])
        rate = s["control_rate"] if s["lqr_design"] == "discrete" else None
        kw = {k: s[f"lqr_{k}"] for k in ("q", "r") if f"lqr_{k}" in s}
        try:
            self.K, self.P = lqr_design(model, control_rate=rate, **kw)
        except ConfigError as exc:   # a bad design input; anything else is a bug: its traceback
            raise ConfigError(f"{v.path}: {exc}") from None
        changes = {k[6:]: val for k, val in s.items() if k.startswith("plant_")}
        try:
            self.plant = model.replace(**changes) if changes else model
        except Exception as exc:
            raise ConfigError(f"{v.path}: {exc}") from None
        # the same directions w for every variant (seeded by the study only): variants with the
        # same P test the very same states, so their levels compare like with like
        rng = np.random.default_rng(np.random.SeedSequence([spec.seed, 4]))
        self.unit_e, self.kinds = ellipsoid_directions(self.P, spec.roa.samples_on,
                                                       spec.roa.samples_inside, rng)
        self.lo = None     # largest level confirmed so far
        self.hi = None     # smallest level that failed so far
        self.step = 0
        self.done = False
        self.history: list[dict] = []

    def next_level(self, roa) -> float | None:
        if self.done:
            return None
        if self.step < 2:   # the bracket first: level_max, then level_min
            return (roa.level_max, roa.level_min)[self.step]
        if self.step >= roa.max_steps or self.hi / self.lo - 1.0 <= roa.rel_tol:
            self.done = True
            return None
        return math.sqrt(self.lo * self.hi)

    def record(self, level: float, ok: bool, rate: float, roa) -> None:
        self.history.append({"step": self.step, "level": level, "confirmed": ok,
                             "success_rate": rate})
        if ok:   # (level_max confirmed at the first step: done)
            self.lo, self.done = level, self.done or self.step == 0
        elif self.step == 1:   # level_min failed: nothing is confirmed
            self.lo, self.done = 0.0, True
        else:
            self.hi = level
        self.step += 1


def run_roa_study(spec: StudySpec, out, executor: Executor | None = None, force: bool = False,
                  progress: bool = False, report: bool = True, allow_other_version: bool = False):
    """Bisection of the confirmed level for every variant; one part per (variant, level)."""
    t0 = time.perf_counter()
    check_size(spec)
    roa = spec.roa
    variants = [_Variant(spec, i) for i in range(len(roa.variants))]
    store = StudyStore(out, spec, allow_other_version=allow_other_version)
    store.open(force=force, extra={"n_variants": len(variants)})
    have = store.finished()
    n_per = roa.samples_on + roa.samples_inside
    own, ex = executor is None, executor
    if own:   # one process per variant (levels of a variant are sequential), threads for the rest
        cores = LocalExecutor().workers
        n_proc = min(len(variants), cores)
        ex = LocalExecutor(workers=n_proc, threads=max(1, cores // n_proc))
    if isinstance(ex, LocalExecutor):  # compile once here; the workers then load the cache
        v0 = variants[0]
        lqr_batch(v0.plant, v0.K, v0.P, UPRIGHT[None, :], 0.002, threads=1)
    est = 2 + math.ceil(math.log2(max(1.0, math.log(roa.level_max / roa.level_min)
                                        / math.log1p(roa.rel_tol))))
    bar = _Progress(len(variants) * min(roa.max_steps, est) * n_per, 0, 0, progress, spec.name)
    names: list[str] = []
    computed = 0

    def finish(name: str, v: _Variant, level: float, ok) -> None:
        ok = np.asarray(ok, dtype=bool)
        names.append(name)
        bar.update(n_per, int(ok.sum()))
        v.record(level, bool(ok.all()), float(ok.mean()) if ok.size else float("nan"), roa)

    try:
        while True:
            todo = {}
            for v in variants:
                level = v.next_level(roa)
                if level is None:
                    continue
                name = f"roa-{v.index:02d}-{v.step:03d}"
                e = v.unit_e * math.sqrt(level)   # the level's states: on and inside its boundary
                x0 = UPRIGHT[None, :] + e
                t = store.read_part(name, expect_rows=n_per) if name in have else None
                if t is not None and np.allclose(t.column("level").to_numpy(), level, rtol=1e-12):
                    finish(name, v, level, t.column("success").to_numpy(zero_copy_only=False))
                    continue
                todo[name] = (v, level, x0, e, _level_task(spec, v, x0))
            if not todo and all(v.done for v in variants):
                break

            def on_result(name, res, todo=todo):
                nonlocal computed
                v, level, x0, e, _ = todo[name]
                cols = _level_columns(v, level, x0, e, res)
                store.write_part(name, cols)
                computed += n_per
                finish(name, v, level, cols["success"])

            ex.run(run_roa_chunk, {k: t[4] for k, t in todo.items()}, on_result)
    finally:
        bar.close()
        if own:
            ex.close()
    levels = roa_levels(variants, spec)
    write_text_atomic(Path(out) / "roa.json", json.dumps(levels, indent=2) + "\n")
    table = store.consolidate(sorted(names), sort_by=None)
    result = StudyResult(out=Path(out), spec=spec, table=table, n_runs=table.num_rows,
                         computed=computed, elapsed=time.perf_counter() - t0,
                         summary={"roa": levels})
    if report:
        write_roa_report(out, spec, table, levels)
    return result


def _level_task(spec: StudySpec, v: _Variant, x0) -> dict:
    """The task of :func:`run_roa_chunk` for the starts ``x0`` of one level of ``v``."""
    s, roa = v.s, spec.roa
    return {"plant": tuple(v.plant.as_array()), "K": v.K, "P": v.P, "initial_states": x0,
            "duration": spec.duration, "done_level": roa.done_level,
            **{k: s[k] for k in ("control_rate", "substeps", "u1_max", "u2_max", "rail")},
            "abort_level": max(1e3, 10.0 * roa.level_max), "threads": None}


def _level_columns(v: _Variant, level: float, x0, e, res: dict) -> dict:
    """One level's part of the table (``success``: converged and V stayed below the
    variant's ``stay_below``)."""
    n_per = len(x0)
    ok = res["converged"] & (res["v_max"] <= v.s["stay_below"])
    return {"variant": np.full(n_per, v.name), "step": np.full(n_per, v.step),
            "level": np.full(n_per, level), "kind": v.kinds, "sample": np.arange(n_per),
            **{f"e_{sname}": e[:, j] for j, sname in enumerate(STATE)},
            **{f"start_{sname}": x0[:, j] for j, sname in enumerate(STATE)},
            "success": ok, "converged": res["converged"], "v_max": res["v_max"],
            "v_end": res["v_end"], "stop_reason": res["stop_reason"], "t_end": res["t_end"]}


def roa_levels(variants, spec) -> dict:
    out = {}
    for v in variants:
        s = {k: (None if isinstance(val, float) and math.isinf(val) else val)
             for k, val in v.s.items()}
        out[v.name] = {"confirmed_level": v.lo, "failed_level": v.hi, "steps": v.step,
                       "samples_per_level": spec.roa.samples_on + spec.roa.samples_inside,
                       "at_least_level_max": bool(v.lo == spec.roa.level_max),
                       "below_level_min": bool(v.lo == 0.0), "settings": s,
                       "history": v.history}
    return out
