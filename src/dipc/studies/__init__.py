"""Studies: many seeded runs of the swing-up, resumable, on local processes or a Dask cluster.

A study file (TOML, see ``docs/studies.md``) names the axes to vary — start states, plant
parameters (model mismatch), gains, LQR weights, limits, noise, delay, control rate — how to
sample them (grid, uniform random, Latin hypercube; seeded) and the metrics to keep. ``dipc study
STUDY.toml`` runs it in chunks on the compiled batch path (:func:`dipc.simulate_many`), writes
one Parquet table (a row per run) as it goes and a report at the end.

Library use::

    from dipc.studies import load_study, run_study
    res = run_study("examples/studies/robustness.toml", out="results/robustness")
    res.table            # pyarrow.Table, one row per run

Needs the ``studies`` extra (pyarrow, dask[distributed], tqdm).
"""

from __future__ import annotations

from .builtin import BUILTIN
from .engine import StudyResult, run_study
from .executors import DaskExecutor, InlineExecutor, LocalExecutor, make_executor
from .roa import lqr_batch
from .sampling import build_plan, latin_hypercube, uniform
from .spec import StudySpec, load_study, parse_study
from .store import read_table

__all__ = ["BUILTIN", "StudyResult", "run_study", "DaskExecutor", "InlineExecutor",
           "LocalExecutor", "make_executor", "lqr_batch", "build_plan", "latin_hypercube",
           "uniform", "StudySpec", "load_study", "parse_study", "read_table"]
