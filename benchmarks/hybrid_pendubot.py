"""The ``hybrid`` pendubot controller's hand-over levels (issue 22): the grid of
(rate_weight, track_level, balance_level) searched against robustness v2's sweeps that the
levels move (velocity noise, perturbations and, found on 2026-12-24, the delay; the score of the nominal run does not move
while the levels stay above its largest measure, 0.029 tracking and 5e-7 balancing), with the
seed given; the pick then checked on a second seed and in the full row of
``dipc benchmark --plant pendubot --boxes dfki --controllers hybrid`` (docs/generalization.md,
"The hybrid: trajopt that recovers"; docs/decisions.md).

Run: ``python benchmarks/hybrid_pendubot.py [SEED] [i,j,…]`` (the rows i, j … of :data:`GRID`,
default all; seconds per row once compiled, about 6 minutes of CPU in 2026-12 before the
loop's speed-ups). Prints one JSON line per row.
"""

from __future__ import annotations

import json
import sys
import time

from dipc import dfki

#: the candidates (rate_weight, track_level, balance_level), in the order they were run
GRID = [(1.0, 30.0, 3.0), (1.0, 100.0, 100.0), (1.0, 300.0, 300.0), (1.0, 1000.0, 1000.0),
        (0.0, 30.0, 3.0), (0.0, 30.0, 0.5), (0.0, 3.0, 3.0),
        # added on 2026-12-24 (the pulses as dfki's torques): 0.1's row and neighbours of the default
        (0.1, 30.0, 3.0), (0.0, 30.0, 1.0), (0.0, 30.0, 10.0), (0.0, 100.0, 3.0)]
SWEEPS = ("velocity_noise", "perturbations", "delay")


def row(i: int, seed: int) -> dict:
    rw, track, balance = GRID[i]
    t0 = time.process_time()
    r = dfki.robustness("hybrid", seed=seed, sweeps=SWEEPS, u1_max=6.0, rate_weight=rw,
                        track_level=track, balance_level=balance)
    return {"row": i, "seed": seed, "rate_weight": rw, "track_level": track,
            "balance_level": balance, **{s: r[s] for s in SWEEPS},
            "cpu_s": round(time.process_time() - t0)}


if __name__ == "__main__":
    seed = int(sys.argv[1]) if len(sys.argv) > 1 else 0
    rows = [int(v) for v in sys.argv[2].split(",")] if len(sys.argv) > 2 else range(len(GRID))
    for i in rows:
        print(json.dumps(row(i, seed)), flush=True)
