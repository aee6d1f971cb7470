"""CPU time per step of the environments' compiled step, this tree beside another, in one run.

    python benchmarks/env_step.py                          # this tree alone
    python benchmarks/env_step.py --against OTHER/src --rounds 5

Each round runs, in turn, a fresh process per tree (``PYTHONPATH`` = that tree's ``src``) that
warms the step (compile or load the loop cache), then times 10 blocks of ``steps`` steps of: the
single DIPC environment (``.unwrapped``, default settings), and the vector environment of 8
sub-envs with sensor noise and delay, serial (``threads=1``) and over numba's threads. CPU time
of the process (``time.process_time``: every thread's), not wall time (the machine is shared),
per step, the least over the blocks; the table gives each tree's median over the rounds and
their ratio. Actions are drawn before the clock starts.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent / "src"
CASES = ("single", "vector8_serial", "vector8_parallel")


def _time(step, acts, blocks: int = 10) -> float:
    """The least CPU time per step over ``blocks`` blocks of the steps (the least is the one
    least disturbed by the machine's other work)."""
    best = float("inf")
    for _ in range(blocks):
        t0 = time.process_time()
        for a in acts:
            step(a)
        best = min(best, (time.process_time() - t0) / len(acts))
    return best


def worker(steps: int) -> dict:
    """Seconds of CPU per step of each case, in this process's ``dipc``."""
    import gymnasium as gym
    import numpy as np

    import dipc.envs  # noqa: F401

    out = {}
    env = gym.make("dipc/DIPCSwingUp-v0").unwrapped
    acts = np.random.default_rng(0).uniform(-1, 1, (steps, 2))
    env.reset(seed=0)
    env.step(acts[0])
    out["single"] = _time(lambda a: env.step(a)[2] and env.reset(), acts)
    for name, threads in (("vector8_serial", 1), ("vector8_parallel", None)):
        vec = gym.make_vec("dipc/DIPCSwingUp-v0", num_envs=8, threads=threads, noise_std=0.02,
                           delay=2)
        acts = np.random.default_rng(1).uniform(-1, 1, (steps, 8, 2))
        vec.reset(seed=0)
        vec.step(acts[0])
        out[name] = _time(vec.step, acts)
    return out


def _round(src: Path, steps: int) -> dict:
    env = {**os.environ, "PYTHONPATH": str(src)}
    res = subprocess.run([sys.executable, __file__, "--worker", str(steps)], env=env,
                         capture_output=True, text=True, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--against", type=Path, help="another tree's src directory")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--worker", type=int, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        print(json.dumps(worker(args.worker)))
        return 0
    trees = {"this": HERE, **({"other": args.against.resolve()} if args.against else {})}
    got = {t: [] for t in trees}
    for _ in range(args.rounds):
        for t, src in trees.items():
            got[t].append(_round(src, args.steps))
    print("| case | " + " | ".join(f"{t} µs/step" for t in trees) + (" | this/other |" if
                                                                      args.against else " |"))
    for c in CASES:
        med = {t: statistics.median(r[c] for r in got[t]) * 1e6 for t in trees}
        ratio = f" | {med['this'] / med['other']:.3f}" if args.against else ""
        print(f"| {c} | " + " | ".join(f"{v:.2f}" for v in med.values()) + ratio + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
