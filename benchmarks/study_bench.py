"""Benchmark of ``dipc study``: the 10 101-run robustness study on the local executor, and the
same study (fewer starts) on 1 vs 2 local Dask workers.

    python benchmarks/study_bench.py                 # everything
    python benchmarks/study_bench.py --skip-dask     # the local executor only
    python benchmarks/study_bench.py --dask-starts 8 # Dask comparison on 13 × 21 × 8 runs

Every case starts from an empty folder (nothing reused) after one warm-up run that loads numba's
cache in this process; worker start-up (spawn, imports, cache load) is inside the timings (the
Dask cluster's start is not). CPU time counts this process and the local workers, not the Dask
workers (their CPU column is the client's alone). The
target is ≤ 60 s for the 10 000-run study on 2 cores. Prints a Markdown table; ``--json FILE``
also writes the numbers.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

from dipc.studies import DaskExecutor, InlineExecutor, LocalExecutor, parse_study, run_study
from dipc.studies.builtin import ROBUSTNESS


def _cpu() -> float:
    """CPU seconds of this process and of its finished children (the local workers)."""
    import resource

    me = resource.getrusage(resource.RUSAGE_SELF)
    ch = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + ch.ru_utime + ch.ru_stime


def _warm() -> None:
    """Load (or compile) the batch kernel in a worker before the clock starts."""
    import numpy as np

    import dipc

    dipc.simulate_many(np.array([dipc.PAPER_START]), 0.01, threads=1)


def timed(spec, make_executor, root: Path, label: str) -> dict:
    """Run ``spec`` on a fresh executor; the executor is closed (workers reaped) in the timing."""
    out = root / label.replace(" ", "_").replace(",", "")
    shutil.rmtree(out, ignore_errors=True)
    c0 = _cpu()
    t0 = time.perf_counter()
    with make_executor() as ex:
        res = run_study(spec, out, ex, report=False, progress=False)
    wall = time.perf_counter() - t0
    cpu = _cpu() - c0
    return {"case": label, "runs": res.n_runs, "wall_s": round(wall, 2),
            "runs_per_s": round(res.n_runs / wall, 1), "cpu_s": round(cpu, 1),
            "ms_per_run_cpu": round(1000 * cpu / res.n_runs, 2),
            "success": round(res.success_rate, 4)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--skip-local", action="store_true")
    ap.add_argument("--skip-dask", action="store_true")
    ap.add_argument("--dask-starts", type=int, default=8,
                    help="starts per perturbation value in the Dask comparison (default 8)")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    rows = []
    root = Path(tempfile.mkdtemp(prefix="dipc-study-bench-"))
    try:
        warm = parse_study(ROBUSTNESS.replace("n = 37", "n = 1").replace('name = "robustness"',
                                                                           'name = "warm"'))
        run_study(warm, root / "warm", InlineExecutor(), report=False, progress=False)
        if not args.skip_local:
            spec = parse_study(ROBUSTNESS, "builtin:robustness")
            rows.append(timed(spec, lambda: LocalExecutor(workers=args.workers), root,
                              f"local, {args.workers} processes"))
        if not args.skip_dask:
            import distributed

            small = parse_study(ROBUSTNESS.replace("n = 37", f"n = {args.dask_starts}"),
                                "robustness-small")
            rows.append(timed(small, lambda: LocalExecutor(workers=args.workers), root,
                              f"local, {args.workers} processes (small)"))
            for n in (1, 2):
                with distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                              host="127.0.0.1", dashboard_address=None,
                                              silence_logs=40) as cluster, \
                        distributed.Client(cluster) as client:
                    client.wait_for_workers(n)
                    client.run(_warm)
                    rows.append(timed(small, lambda c=client: DaskExecutor(client=c), root,
                                      f"dask, {n} worker{'s' if n > 1 else ''} (small)"))
    finally:
        shutil.rmtree(root, ignore_errors=True)
    print(f"dipc study benchmark on {os.cpu_count()} cores, Python {sys.version.split()[0]}")
    print("| case | runs | wall [s] | runs/s | CPU [s] | CPU ms/run | success |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['case']} | {r['runs']} | {r['wall_s']} | {r['runs_per_s']} | {r['cpu_s']} | "
              f"{r['ms_per_run_cpu']} | {100 * r['success']:.1f} % |")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
