"""Side by side with a release: the same workloads on this tree and on an earlier commit.

    python benchmarks/vs_release.py                  # against 0.1.0 (commit fafb61e), 3 rounds
    python benchmarks/vs_release.py --baseline REV --rounds 5 --runs 10000

The baseline's ``src/`` is taken from git (``git archive REV src``) into a temporary folder; each
contender runs in its own child processes with its own empty numba and loop caches, in
interleaved rounds (baseline, then this tree, every round), so a neighbour loading the machine
for a while moves both sides of a ratio alike. Workloads:

* **first call**: a new process, an empty cache, ``import dipc`` and the first 0.01 s
  ``dipc.simulate`` (compiling the closed loop), and then the first ``simulate_many`` of four
  runs (compiling the batch);
* **one swing-up**: the paper's 8 s run through ``dipc.simulate``, best of 20 in a warm process;
* **batch**: ``dipc.simulate_many`` of ``--runs`` seeded random rest starts (8 s each, 2 threads).

Writes ``benchmarks/results/local/vs-<REV>.json`` (untracked) and prints a table of medians and
ratios (this tree / baseline; < 1 is faster).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RELEASE_0_1_0 = "fafb61e"

_CHILD = r"""
import json, math, sys, time
t0 = time.perf_counter()
import numpy as np
import dipc
what, runs = sys.argv[1], int(sys.argv[2])
out = {}
if what == "first":
    c = dipc.SwingUpController(dipc.PAPER)
    dipc.simulate(dipc.PAPER, c, dipc.PAPER_START, 0.01)
    out["first_simulate_s"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    dipc.simulate_many(np.array([dipc.PAPER_START] * 4), duration=0.01)
    out["first_batch_s"] = time.perf_counter() - t1
else:
    c = dipc.SwingUpController(dipc.PAPER)
    dipc.simulate(dipc.PAPER, c, dipc.PAPER_START, 8.0)
    best = math.inf
    for _ in range(20):
        t1 = time.perf_counter()
        dipc.simulate(dipc.PAPER, c, dipc.PAPER_START, 8.0)
        best = min(best, time.perf_counter() - t1)
    out["swingup_s"] = best
    rng = np.random.default_rng(2024)
    x0 = np.zeros((runs, 6))
    x0[:, 0] = rng.uniform(-0.1, 0.1, runs)
    x0[:, 2] = rng.uniform(0.2, math.pi - 0.2, runs)
    x0[:, 4] = rng.uniform(-math.pi, math.pi, runs)
    dipc.simulate_many(x0[:8], duration=8.0)
    t1 = time.perf_counter()
    r = dipc.simulate_many(x0, duration=8.0)
    out["batch_s"] = time.perf_counter() - t1
    out["batch_success"] = float(np.mean(r["success"]))
print(json.dumps(out))
"""


def _child(src: Path, cache: Path, what: str, runs: int) -> dict:
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(cache / "numba"),
               DIPC_LOOP_CACHE=str(cache / "loops"))
    res = subprocess.run([sys.executable, "-c", _CHILD, what, str(runs)], env=env,
                         capture_output=True, text=True, timeout=3600, check=False)
    if res.returncode != 0:
        raise SystemExit(f"benchmark child failed ({src}):\n{res.stderr[-2000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def _median(v):
    v = sorted(v)
    return v[len(v) // 2] if len(v) % 2 else 0.5 * (v[len(v) // 2 - 1] + v[len(v) // 2])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default=RELEASE_0_1_0, help="git revision (default: 0.1.0)")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--runs", type=int, default=10000)
    a = ap.parse_args(argv)
    if a.rounds < 1 or a.runs < 8:
        raise SystemExit("--rounds must be ≥ 1 and --runs ≥ 8")
    with tempfile.TemporaryDirectory(prefix="dipc-vs-") as tmp:
        tmp = Path(tmp)
        base = tmp / "baseline"
        base.mkdir()
        arc = subprocess.run(["git", "-C", str(ROOT), "archive", a.baseline, "src"],
                             capture_output=True, check=False)
        if arc.returncode != 0:
            raise SystemExit(f"--baseline {a.baseline!r}: not a revision of this repository")
        subprocess.run(["tar", "-x", "-C", str(base)], input=arc.stdout, check=True)
        sides = {"baseline": base / "src", "this": ROOT / "src"}
        rows: dict[str, dict[str, list]] = {s: {} for s in sides}
        for r in range(a.rounds):
            for side, src in sides.items():
                cache = tmp / f"cache-{side}-{r}"
                res = _child(src, cache, "first", a.runs)
                res.update(_child(src, cache, "warm", a.runs))
                for k, v in res.items():
                    rows[side].setdefault(k, []).append(v)
                print(f"round {r + 1}/{a.rounds} {side}: "
                      + ", ".join(f"{k} {v:.4g}" for k, v in res.items()), flush=True)
    keys = ("first_simulate_s", "first_batch_s", "swingup_s", "batch_s")
    table = {k: {"baseline": _median(rows["baseline"][k]), "this": _median(rows["this"][k]),
                 "ratio_per_round": [t / b for t, b in zip(rows["this"][k], rows["baseline"][k],
                                                           strict=True)]} for k in keys}
    for k in keys:
        table[k]["ratio_median"] = _median(table[k]["ratio_per_round"])
    result = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "baseline": a.baseline,
              "rounds": a.rounds, "runs": a.runs, "load_average_at_end": os.getloadavg(),
              "success": {s: rows[s]["batch_success"] for s in sides}, "table": table}
    out = ROOT / "benchmarks" / "results" / "local"
    out.mkdir(parents=True, exist_ok=True)
    (out / f"vs-{a.baseline}.json").write_text(json.dumps(result, indent=2) + "\n")
    print(f"\n| workload | {a.baseline} | this tree | ratio (median; per round) |\n|---|---|---|---|")
    for k in keys:
        t = table[k]
        per = ", ".join(f"{x:.3f}" for x in t["ratio_per_round"])
        print(f"| {k} | {t['baseline']:.4g} s | {t['this']:.4g} s | {t['ratio_median']:.3f} ({per}) |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
