"""Run a study: plan, resume, execute in chunks, store, consolidate, summarize.

:func:`run_study` is the library face of ``dipc study``. It is resumable by construction: the
plan is a pure function of the study file, every finished chunk is a file on disk, and a start
with the same file (same hash) in the same folder only runs the chunks that have no file yet.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from .. import _outdir
from ..errors import ConfigError
from .executors import Executor, LocalExecutor, refuse_in_spawn_bootstrap
from .result import StudyResult, _Progress, show_progress  # noqa: F401  (re-exported)
from .roa import run_roa_study
from .runner import run_chunk, validate_plan, warm_up
from .sampling import Plan, build_plan, chunk_seed
from .spec import StudySpec, load_study
from .store import StudyStore
from .summary import write_report


def chunk_task(spec: StudySpec, plan: Plan, i: int, threads: int | None = None) -> dict:
    rows = plan.rows(*plan.chunk_bounds(i))
    cols = {k: v for k, v in rows.items() if k == "run" or k == "sweep" or k in plan.axis_columns}
    task = {"columns": cols, "base": plan.base, "model": spec.model,
            "noise_profile": spec.noise_profile, "duration": spec.duration,
            "metrics": spec.metrics, "seed": chunk_seed(spec.seed, i), "threads": threads}
    if not spec.paper_pair:   # another (plant, controller) pair: its names go with the task
        task.update(plant=spec.axes.plant, controller=spec.axes.controller)
    return task


def run_study(study, out=None, executor: Executor | None = None, force: bool = False,
              quiet: bool = True, report: bool = True, progress: bool | None = None,
              allow_other_version: bool = False) -> StudyResult:
    """Run (or resume) ``study`` (a path, ``builtin:NAME`` or a :class:`StudySpec`) into ``out``.

    ``executor`` defaults to local processes. ``progress`` defaults to a bar on a terminal
    unless ``quiet``. Results in ``out`` computed by another dipc version are refused unless
    ``allow_other_version`` (or ``force``, which discards them). Returns the consolidated table
    and what was done.
    """
    refuse_in_spawn_bootstrap()
    spec = study if isinstance(study, StudySpec) else load_study(study)
    out = _outdir.as_path(out, "out") if out is not None else Path("results") / spec.name
    progress = show_progress(quiet) if progress is None else progress
    # the whole study holds the folder: a second study (or command) on it is refused
    with _outdir.folder_lock(out):
        return _run_locked(spec, out, executor, force, report, progress, allow_other_version)


def _run_locked(spec: StudySpec, out: Path, executor, force: bool, report: bool,
                progress: bool, allow_other_version: bool = False) -> StudyResult:
    if spec.kind == "roa":
        return run_roa_study(spec, out, executor, force=force, progress=progress, report=report,
                             allow_other_version=allow_other_version)
    t0 = time.perf_counter()
    plan = build_plan(spec)
    if plan.n == 0:
        raise ConfigError("study: the sweeps give no runs")
    validate_plan(spec, plan)
    store = StudyStore(out, spec, allow_other_version=allow_other_version)
    store.open(force=force, extra={"n_runs": plan.n, "n_chunks": plan.n_chunks,
                                   "chunk_size": plan.chunk_size})
    names = [f"chunk-{i:06d}" for i in range(plan.n_chunks)]
    have = store.finished()
    done_runs, ok_runs, pending = 0, 0, {}
    for i, nm in enumerate(names):
        lo, hi = plan.chunk_bounds(i)
        t = store.read_part(nm, expect_rows=hi - lo) if nm in have else None
        if t is not None:
            done_runs += hi - lo
            ok_runs += int(np.sum(t.column("success").to_numpy(zero_copy_only=False)))
        else:
            pending[nm] = i
    computed = 0
    if pending:
        own = executor is None
        ex = LocalExecutor() if own else executor
        if isinstance(ex, LocalExecutor):
            warm_up(spec)
        bar = _Progress(plan.n, done_runs, ok_runs, progress, spec.name)
        tasks = {nm: chunk_task(spec, plan, i) for nm, i in pending.items()}

        def on_result(nm, res):
            nonlocal computed
            lo, hi = plan.chunk_bounds(pending[nm])
            rows = plan.rows(lo, hi)
            if not np.array_equal(np.asarray(res["run"]), rows["run"]):
                raise ConfigError(f"chunk {nm}: the worker returned other runs than asked "
                                  "(a different dipc version on the worker?)")
            store.write_part(nm, {**rows, **{k: v for k, v in res.items() if k != "run"}})
            computed += hi - lo
            bar.update(hi - lo, int(np.sum(res["success"])))

        try:
            ex.run(run_chunk, tasks, on_result)
        finally:
            bar.close()
            if own:
                ex.close()
    table = store.consolidate(names)
    result = StudyResult(out=out, spec=spec, table=table, n_runs=plan.n, computed=computed,
                         elapsed=time.perf_counter() - t0)
    if report:
        result.summary = write_report(out, spec, table)
    return result
