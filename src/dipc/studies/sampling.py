"""Sampling designs (grid, uniform random, Latin hypercube) and the run plan of a study.

All randomness comes from ``numpy.random.default_rng`` seeded from the study's seed: the same
study file gives the same plan on any machine, so a resumed study and a cluster run compute
exactly the runs of the first attempt.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from ..core.registry import plant as registered_plant
from ..errors import ConfigError
from ..sim import MAX_STEP
from .runner import Columns
from .spec import AxisSpec, StudySpec, SweepSpec, spec_error

# ---- designs --------------------------------------------------------------------------------

def uniform(n: int, d: int, rng: np.random.Generator) -> np.ndarray:
    """n points uniform in the unit cube [0, 1)^d."""
    return rng.random((n, d))


def latin_hypercube(n: int, d: int, rng: np.random.Generator) -> np.ndarray:
    """n points in [0, 1)^d, one in each of the n equal slices of every coordinate.

    Each coordinate is a random permutation of the slices 0 … n−1 with a uniform position
    inside its slice (McKay, Beckman and Conover's design).
    """
    u = np.empty((n, d))
    for j in range(d):
        u[:, j] = (rng.permutation(n) + rng.random(n)) / n
    return u


def grid(levels: list[np.ndarray]) -> list[np.ndarray]:
    """Full factorial of the level lists (first axis slowest); one column per axis."""
    if not levels:
        return []
    idx = np.array(list(itertools.product(*[range(len(v)) for v in levels])), dtype=np.int64)
    return [np.asarray(v, dtype=object if np.asarray(v).dtype.kind in "OUSb" else None)[idx[:, j]]
            for j, v in enumerate(levels)]


def _seed(*words: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([int(w) for w in words]))


def chunk_seed(study_seed: int, chunk: int) -> int:
    """The noise seed handed to simulate_many for one chunk (independent of who runs it)."""
    return int(np.random.SeedSequence([study_seed, 3, chunk]).generate_state(1)[0])


# ---- base values ----------------------------------------------------------------------------

def _resolve(value, base):
    if isinstance(value, dict):
        (mode, x), = value.items()
        return base * (1.0 + x) if mode == "relative" else base + x
    return value


def resolve_base(spec: StudySpec, sweep_fixed: dict | None = None, parent: dict | None = None) -> dict:
    """Every axis's value before sampling: defaults, then [fixed], then the sweep's fixed."""
    if parent is None:
        model = registered_plant(spec.axes.plant).preset(spec.model)   # [fixed] model
        base = {n: getattr(model, n[6:]) if n.startswith("model_") else a.default
                for n, a in spec.axes.axes.items()}
        layer = spec.fixed
    else:
        base, layer = dict(parent), sweep_fixed or {}
    # model first (plant defaults follow it), then everything else
    for k, v in sorted(layer.items(), key=lambda kv: not kv[0].startswith("model_")):
        base[k] = _resolve(v, _ref(base, k))
    return base


def _ref(base: dict, name: str):
    """An axis's value in ``base``; a ``plant_<p>`` left unset (None) is the model's value."""
    v = base[name]
    return base["model_" + name[6:]] if v is None and name.startswith("plant_") else v


def axis_levels(ax: AxisSpec, base: dict) -> np.ndarray:
    """The grid levels of a gridded axis (absolute values)."""
    if ax.values is not None:
        return np.array(ax.values, dtype=object) if ax.kind in ("str", "bool") \
            else np.array(ax.values, dtype=float if ax.kind == "float" else np.int64)
    return _map(ax, np.array([0.5]) if ax.steps == 1 else np.linspace(0.0, 1.0, ax.steps), base)


def _map(ax: AxisSpec, u: np.ndarray, base: dict) -> np.ndarray:
    """Unit coordinates u ∈ [0, 1] to axis values."""
    lo, hi = ax.lo, ax.hi
    if ax.kind == "int":
        if ax.steps is not None:  # grid: evenly spread integers
            return np.unique(np.round(lo + u * (hi - lo)).astype(np.int64))
        return np.minimum(np.floor(lo + u * (hi - lo + 1.0)), hi).astype(np.int64)
    v = np.exp(math.log(lo) + u * (math.log(hi) - math.log(lo))) if ax.log else lo + u * (hi - lo)
    if ax.mode in ("relative", "offset"):   # of the axis's value in base
        return _resolve({ax.mode: v}, _ref(base, ax.name))
    return v


def sweep_points(sw: SweepSpec, base: dict, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """The points of one sweep (without starts and repeats): axis -> values."""
    gridded = [a for a in sw.axes if a.gridded]
    sampled = [a for a in sw.axes if not a.gridded]
    g_cols = grid([axis_levels(a, base) for a in gridded])
    n_grid = len(g_cols[0]) if g_cols else 1
    s_cols, n_s = [], 1
    if sampled:
        u = (latin_hypercube if sw.sampling == "lhs" else uniform)(sw.n, len(sampled), rng)
        s_cols, n_s = [_map(a, u[:, j], base) for j, a in enumerate(sampled)], sw.n
    # grid outer, samples inner (every grid point sees the same samples)
    return {**{a.name: np.repeat(c, n_s) for a, c in zip(gridded, g_cols, strict=True)},
            **{a.name: np.tile(c, n_grid) for a, c in zip(sampled, s_cols, strict=True)}}


# ---- limits ---------------------------------------------------------------------------------

#: the most runs one study may have (the plan and the table are held in memory; docs/studies.md)
MAX_RUNS = 2_000_000
#: the most RK4 steps one study may take in all (runs × duration × control rate × substeps)
MAX_STEPS = 2e10
#: RK4 steps per core-second of the batch path, for the estimate in the messages (measured
#: order of magnitude: 1,000 runs of 8 s at 1 kHz per second on 2 cores)
STEPS_PER_CORE_SECOND = 4e6
#: bytes per run and column of the plan (8-byte values, plus the table written from it)
_BYTES = 16


def _points(sw: SweepSpec) -> int:
    """The number of points of a sweep (grid × samples), counted without building them."""
    n = 1
    for a in sw.axes:
        if a.values is not None:
            n *= len(a.values)
        elif a.steps is not None:   # (an int axis: distinct integers only)
            n *= min(a.steps, int(a.hi - a.lo) + 1) if a.kind == "int" else a.steps
    if any(not a.gridded for a in sw.axes):
        n *= sw.n or 1
    return n


def count_runs(spec: StudySpec) -> int:
    """How many runs a sweep study has: the product of its axis lengths, sweep by sweep (exact
    integers, however large; nothing is built)."""
    n_st = _points(spec.starts) if spec.starts is not None else 1
    return sum(_points(sw) * sw.repeat * (n_st if spec.starts is not None and sw.use_starts else 1)
               for sw in spec.sweeps)


def _too_big(what: str, n_runs: int, steps: float, n_cols: int) -> None:
    gb = n_runs * n_cols * _BYTES / 1e9
    hours = steps / STEPS_PER_CORE_SECOND / 3600.0
    est = (f"{n_runs:,} runs (≈ {gb:.3g} GB of memory for the plan and table), ≈ {steps:.3g} "
           f"RK4 steps (≈ {hours:.3g} core-hours)")
    if n_runs > MAX_RUNS:
        raise ConfigError(f"{what}: {est}: must be ≤ {MAX_RUNS:,} runs per study (see Limits "
                          "in docs/studies.md); use fewer grid steps or sample the axes (random, "
                          "lhs), or split it into several studies")
    if steps > MAX_STEPS:
        raise ConfigError(f"{what}: {est}: must be ≤ {MAX_STEPS:.3g} RK4 steps per study (see "
                          "Limits in docs/studies.md); shorten the duration, lower control_rate "
                          "or substeps, or split it into several studies")


def check_size(spec: StudySpec) -> int:
    """Refuse, before anything is built, a study beyond :data:`MAX_RUNS` runs or
    :data:`MAX_STEPS` steps; returns the number of runs (of one level, for kind = "roa")."""
    if spec.kind == "roa":
        r = spec.roa
        n = r.samples_on + r.samples_inside
        rates = np.array([v.settings["control_rate"] for v in r.variants])
        subs = np.array([v.settings["substeps"] or 0 for v in r.variants])
        steps = n * r.max_steps * float(np.sum(_steps_per_run(spec.duration, rates, subs)))
        _too_big("roa.samples_on + roa.samples_inside", n, steps, 20)
        return n
    n = count_runs(spec)
    names = {a.name for a in spec.sampled_axes} | set(spec.axes.state)
    per_run = spec.duration / MAX_STEP   # at least one RK4 step per ms of simulated time
    _too_big("study", n, n * per_run, len(names) + 4 + len(spec.metrics))
    return n


def _steps_per_run(duration: float, rate: np.ndarray, substeps: np.ndarray) -> np.ndarray:
    """RK4 steps of each run: control samples × substeps (0: SimConfig's rule, step ≤ 1 ms)."""
    rate = np.where(np.isfinite(rate) & (rate > 0), rate, 1.0 / MAX_STEP)
    rule = np.maximum(1.0, np.ceil(1.0 / (MAX_STEP * rate) - 1e-9))
    sub = np.where(substeps > 0, substeps, rule)
    with np.errstate(over="ignore"):   # a rate near the float limit: inf steps, refused as such
        return np.round(duration * rate) * sub


def check_work(spec: StudySpec, plan: Plan) -> float:
    """The RK4 steps of the whole plan (refused beyond :data:`MAX_STEPS`)."""
    c = Columns(plan.columns, plan.base, spec.axes)
    sub = c.get("substeps").astype(float) if c.differs("substeps") else np.zeros(plan.n)
    steps = float(np.sum(_steps_per_run(spec.duration, c.get("control_rate").astype(float), sub)))
    _too_big("study", plan.n, steps, len(plan.columns) + len(spec.metrics))
    return steps


# ---- the plan -------------------------------------------------------------------------------

#: the column type of each axis kind
_DTYPES = {"float": np.float64, "int": np.int64, "bool": np.bool_, "str": str}


@dataclass
class Plan:
    """Every run of a study: one row per run, columns of absolute axis values."""

    columns: dict            # name -> np.ndarray (run, sweep, repeat?, axes…, *_rel/_offset)
    axis_columns: list       # the axis names among the columns
    base: dict               # axis -> value after [fixed] (what a column not listed takes)
    varied: dict             # sweep name -> axes it samples
    n: int
    chunk_size: int
    paths: dict = None       # sweep name -> key path in the study file (for messages)

    @property
    def n_chunks(self) -> int:
        return (self.n + self.chunk_size - 1) // self.chunk_size

    def chunk_bounds(self, i: int) -> tuple[int, int]:
        lo = i * self.chunk_size
        return lo, min(self.n, lo + self.chunk_size)

    def rows(self, lo: int, hi: int) -> dict:
        return {k: v[lo:hi] for k, v in self.columns.items()}


def build_plan(spec: StudySpec) -> Plan:
    """All runs of a sweep study, in a fixed order: sweeps in file order; inside a sweep its
    points (grid outer, samples inner), then repeats, then the [starts]."""
    if spec.kind != "sweep":
        raise spec_error("study.kind", spec.kind, "'sweep' for a run plan")
    check_size(spec)
    gbase = resolve_base(spec)
    starts = None
    if spec.starts is not None:
        rng = _seed(spec.seed, 2) if spec.starts.seed is None else _seed(spec.starts.seed)
        starts = sweep_points(spec.starts, gbase, rng)
    names: set[str] = {f"start_{s}" for s in spec.axes.state}
    order_key, table = spec.axes.order_key, spec.axes
    blocks, varied = [], {}
    for i, sw in enumerate(spec.sweeps):
        sbase = resolve_base(spec, sw.fixed, gbase)
        rng = _seed(spec.seed, 1, i) if sw.seed is None else _seed(sw.seed)
        pts = sweep_points(sw, sbase, rng)
        n_pts = len(next(iter(pts.values()))) if pts else 1
        reps = sw.repeat
        use = starts if (starts is not None and sw.use_starts) else None
        n_st = len(next(iter(use.values()))) if use else 1
        n_rows = n_pts * reps * n_st
        cols = {k: np.repeat(v, reps * n_st) for k, v in pts.items()}
        if use:
            for k, v in use.items():
                if k not in cols:
                    cols[k] = np.tile(v, n_pts * reps)
        cols["repeat"] = np.tile(np.repeat(np.arange(reps, dtype=np.int64), n_st), n_pts)
        cols["sweep"] = np.full(n_rows, sw.name, dtype=object)
        blocks.append((sbase, cols, n_rows))
        varied[sw.name] = [a.name for a in sw.axes] + (list(use) if use else [])
        names |= (set(cols) - {"repeat", "sweep"}) | set(sw.fixed)
    axis_cols = sorted(names, key=order_key)
    n = sum(b[2] for b in blocks)
    columns = {"run": np.arange(n, dtype=np.int64)}
    for k in ["sweep", "repeat", *axis_cols]:
        dt = _DTYPES["str" if k == "sweep" else table.axes[k].kind if k in table.axes else "int"]
        fill = object if dt is str else dt   # np.full(…, str) is '<U1'
        parts = [cols[k] if k in cols else np.full(n_rows, _ref(sbase, k), dtype=fill)
                 for sbase, cols, n_rows in blocks]
        columns[k] = (np.concatenate(parts) if parts else np.empty(0)).astype(dt)
    if not any(sw.repeat > 1 for sw in spec.sweeps):
        del columns["repeat"]
    for k in sorted({a.name for a in spec.sampled_axes if a.mode == "relative"}, key=order_key):
        ref = _ref(gbase, k)
        columns[k + "_rel"] = columns[k] / ref - 1.0 if ref else np.full(n, np.nan)
    for k in sorted({a.name for a in spec.sampled_axes if a.mode == "offset"}, key=order_key):
        columns[k + "_offset"] = columns[k] - _ref(gbase, k)
    plan = Plan(columns=columns, axis_columns=axis_cols, base=gbase, varied=varied, n=n,
                chunk_size=spec.chunk_size, paths={sw.name: sw.path for sw in spec.sweeps})
    check_work(spec, plan)
    return plan
