"""The first call's compile: CPU seconds of the first 0.01 s ``dipc.simulate`` of the paper's
controller in a fresh process with empty caches, and the dearest functions numba compiled on the
way (inclusive of what each compiled inside it).

    python benchmarks/first_compile.py                      # this tree, once
    python benchmarks/first_compile.py --against OTHER/src --rounds 3

With ``--against``, each round runs the other tree and then this one, each in a child process
with its own empty numba, loop and XDG caches (``process_time``: CPU, so a loaded machine moves
both sides alike), and prints every pair and the ratio of the medians (this / other; < 1 is
faster). ``OTHER/src`` may be any earlier tree, e.g. ``git archive c2ec5a4 src | tar -x -C /tmp/c2e``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

_CHILD = r"""
import json, sys, time
from numba.core import event
start, rows = {}, []

class Timer(event.Listener):
    def on_start(self, e):
        start[id(e.data["dispatcher"]), str(e.data["args"])] = time.process_time()

    def on_end(self, e):
        d = e.data["dispatcher"]
        t0 = start.pop((id(d), str(e.data["args"])))
        rows.append((time.process_time() - t0, d.py_func.__module__ + "." + d.py_func.__qualname__))

event.register("numba:compile", Timer())
import dipc
t0 = time.process_time()
dipc.simulate(dipc.PAPER, dipc.SwingUpController(dipc.PAPER), dipc.PAPER_START, 0.01)
first = time.process_time() - t0
print(json.dumps({"first_s": first, "dearest": sorted(rows, reverse=True)[:int(sys.argv[1])]}))
"""


def _child(src: Path, top: int) -> dict:
    with tempfile.TemporaryDirectory(prefix="dipc-fc-") as tmp:
        env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=f"{tmp}/numba",
                   DIPC_LOOP_CACHE=f"{tmp}/loops", XDG_CACHE_HOME=f"{tmp}/xdg")
        res = subprocess.run([sys.executable, "-c", _CHILD, str(top)], env=env,
                             capture_output=True, text=True, timeout=1800, check=False)
    if res.returncode != 0:
        raise SystemExit(f"first-compile child failed ({src}):\n{res.stderr[-2000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--against", type=Path, help="another tree's src/ folder, run alternated")
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--top", type=int, default=15, help="how many functions to list")
    a = ap.parse_args(argv)
    if a.rounds < 1 or a.top < 0:
        raise SystemExit("--rounds must be ≥ 1 and --top ≥ 0")
    if a.against is not None and not (a.against / "dipc" / "__init__.py").is_file():
        raise SystemExit(f"--against {a.against}: must be a src/ folder holding dipc/")
    sides = ([("other", a.against)] if a.against else []) + [("this", ROOT / "src")]
    times: dict[str, list] = {s: [] for s, _ in sides}
    last = {}
    for r in range(a.rounds):
        for side, src in (sides if r % 2 == 0 else sides[::-1]):   # each tree first in turn
            last[side] = _child(src, a.top)
            times[side].append(last[side]["first_s"])
            print(f"round {r + 1}/{a.rounds} {side}: {last[side]['first_s']:.1f} s", flush=True)
    for s, n in last["this"]["dearest"]:
        print(f"{s:7.2f} s  {n}")
    if a.against:
        other, this = statistics.median(times["other"]), statistics.median(times["this"])
        print(f"medians: other {other:.1f} s, this {this:.1f} s, ratio {this / other:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
