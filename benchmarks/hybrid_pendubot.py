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

The tracker's and the catch's weights (issue 22, third pass): ``python
benchmarks/hybrid_pendubot.py weights SEED[,SEED…] [i,j,…]`` runs the rows of :data:`WEIGHTS`
(the hybrid's ``q``, ``r``, ``catch_r``; the plan is not solved again) in all six sweeps at
each seed, and their nominal dfki score; one JSON line per (row, seed).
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

#: the hybrid's tracker and catch weights tried (issue 22, third pass), as multiples of
#: trajopt.TRACKER_WEIGHTS (Q = diag(25, 2.5, 25, 0.4), R = 10): (name, q, r, catch_r), every
#: q and r written out (the hybrid's own default since: row 6, hybrid.HYBRID_WEIGHTS);
#: catch_r None: the tracker's r
_Q, _R = (25.0, 2.5, 25.0, 0.4), (10.0,)
WEIGHTS = [("trajopt's", _Q, _R, None),
           ("angles x0.5", (12.5, 2.5, 12.5, 0.4), _R, None),
           ("angles x2", (50.0, 2.5, 50.0, 0.4), _R, None),
           ("th1 x2", (50.0, 2.5, 25.0, 0.4), _R, None),
           ("th2 x2", (25.0, 2.5, 50.0, 0.4), _R, None),
           ("th1 x0.5", (12.5, 2.5, 25.0, 0.4), _R, None),
           ("th2 x0.5", (25.0, 2.5, 12.5, 0.4), _R, None),
           ("rates x0.3", (25.0, 0.75, 25.0, 0.12), _R, None),
           ("rates x3", (25.0, 7.5, 25.0, 1.2), _R, None),
           ("R x0.3", _Q, (3.0,), None),
           ("R x3", _Q, (30.0,), None),
           ("tracker R x0.3, catch 10", _Q, (3.0,), (10.0,)),
           ("tracker R x3, catch 10", _Q, (30.0,), (10.0,)),
           ("catch R 1", _Q, _R, (1.0,)),
           ("catch R 3", _Q, _R, (3.0,)),
           ("catch R 30", _Q, _R, (30.0,))]


def row(i: int, seed: int) -> dict:
    rw, track, balance = GRID[i]
    t0 = time.process_time()
    r = dfki.robustness("hybrid", seed=seed, sweeps=SWEEPS, u1_max=6.0, rate_weight=rw,
                        track_level=track, balance_level=balance)
    return {"row": i, "seed": seed, "rate_weight": rw, "track_level": track,
            "balance_level": balance, **{s: r[s] for s in SWEEPS},
            "cpu_s": round(time.process_time() - t0)}


def weights_settings(i: int) -> dict:
    """The hybrid's settings of the row i of :data:`WEIGHTS` (the dfki limit included)."""
    _, q, r, catch_r = WEIGHTS[i]
    return {"u1_max": 6.0, "q": q, "r": r, **({} if catch_r is None else {"catch_r": catch_r})}


def weights_row(i: int, seed: int) -> dict:
    """All six sweeps of robustness v2 at ``seed`` and the nominal dfki score of the row i."""
    from dipc.core.registry import plant

    s = weights_settings(i)
    t0 = time.process_time()
    r = dfki.robustness("hybrid", seed=seed, **s)
    nominal = dfki.run("hybrid", **s)
    score = dfki.evaluate(nominal, plant("pendubot").preset(dfki.PRESET))["score"]
    return {"row": i, "name": WEIGHTS[i][0], "seed": seed, "robustness": r["score"],
            **{k: r[k] for k in dfki.SWEEPS}, "score": score,
            "cpu_s": round(time.process_time() - t0)}


if __name__ == "__main__" and sys.argv[1:2] == ["weights"]:
    seeds = [int(v) for v in sys.argv[2].split(",")]
    rows = [int(v) for v in sys.argv[3].split(",")] if len(sys.argv) > 3 else range(len(WEIGHTS))
    for i in rows:
        for sd in seeds:
            print(json.dumps(weights_row(i, sd)), flush=True)
elif __name__ == "__main__":
    seed = int(sys.argv[1]) if len(sys.argv) > 1 else 0
    rows = [int(v) for v in sys.argv[2].split(",")] if len(sys.argv) > 2 else range(len(GRID))
    for i in rows:
        print(json.dumps(row(i, seed)), flush=True)
