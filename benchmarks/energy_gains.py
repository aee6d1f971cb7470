"""The seeded gain search of the ``energy`` baseline (docs/comparison.md, "The energy baseline").

Every combination of :data:`GRID` from each of :data:`N_STARTS` seeded random starts at rest
drawn as the ideal box draws its own (cart at 0, θ1 and θ2 uniform over a full turn of each),
but with the seed :data:`SEARCH_SEED`, not the benchmark's: the search never sees the
benchmark's 18 starts. Each run is the benchmark's: the ideal box (no limits), 10 s at 1 kHz,
balanced = the loop's success test. The rule that picks the defaults: the most starts
balanced, then the shortest mean catch time over the balanced ones. Last, the controller's
defaults (the pick) from :data:`N_CHECK` further starts of a third seed. Run:
``python benchmarks/energy_gains.py`` (2,304 runs, about 2–3 min on two cores once compiled).
"""

from __future__ import annotations

import itertools
import math
import time

import numpy as np

import dipc
from dipc import benchmark as B
from dipc.boxes import load

#: the search's own seed (the benchmark's is dipc.benchmark.SEED) and its number of starts
SEARCH_SEED = 7
N_STARTS = 32
#: a further check of the defaults on starts neither the search nor the benchmark saw
CHECK_SEED, N_CHECK = 99, 200
GRID = {"ke": [2.5, 5.0, 10.0, 20.0, 40.0], "a_max": [5.0, 10.0, 20.0],
        "kp_x": [0.5, 2.0, 8.0], "kd_x": [1.0, 3.0, 6.0],
        "link1": [(25.0, 10.0), (100.0, 20.0), (400.0, 40.0)]}


def search_starts(seed: int = SEARCH_SEED, n: int = N_STARTS) -> np.ndarray:
    """The search's start set: the ideal box's random starts under ``seed``, not the
    benchmark's."""
    assert seed != B.SEED
    _, starts, _ = B.start_set(load("ideal"), n, seed, named={})
    return starts


def check_defaults() -> None:
    """The controller's defaults from :data:`N_CHECK` starts of :data:`CHECK_SEED`."""
    r = dipc.simulate_many(search_starts(CHECK_SEED, N_CHECK), B.DURATION, plant="dipc",
                           controller="energy")
    print(f"defaults on {N_CHECK} further starts (seed {CHECK_SEED}): {int(r['success'].sum())} "
          f"balanced, caught by {np.nanmax(r['t_catch']):.2f} s, cart within "
          f"{r['max_abs_state'][:, 0].max():.2f} m")


def settings_of(combo) -> dict:
    """The controller settings of one combination of :data:`GRID`."""
    s = dict(zip(GRID, combo, strict=True))
    s["kp_th1"], s["kd_th1"] = s.pop("link1")
    return s


def main() -> None:
    starts = search_starts()
    combos = list(itertools.product(*GRID.values()))
    x0, kw = [], {}
    for c in combos:
        s = settings_of(c)
        for st in starts:
            x0.append(st)
            for k, v in s.items():
                kw.setdefault(k, []).append(v)
    t0 = time.perf_counter()
    r = dipc.simulate_many(np.array(x0), B.DURATION, plant="dipc", controller="energy", **kw)
    print(f"{len(x0)} runs ({len(combos)} combinations × {len(starts)} starts, seed "
          f"{SEARCH_SEED}) in {time.perf_counter() - t0:.1f} s")
    n = len(starts)
    rows = []
    for j, c in enumerate(combos):
        ok = np.asarray(r["success"][j * n:(j + 1) * n], dtype=bool)
        tc = np.asarray(r["t_catch"][j * n:(j + 1) * n], dtype=float)
        mean_tc = float(tc[ok].mean()) if ok.any() else math.inf
        rows.append((-int(ok.sum()), mean_tc, settings_of(c)))
    rows.sort(key=lambda row: (row[0], row[1]))
    for bal, mean_tc, s in rows[:10]:
        print(f"  {-bal:2d}/{n} balanced, mean catch {mean_tc:.2f} s: {s}")
    print("combinations balancing every start:", sum(-row[0] == n for row in rows), "of", len(rows))
    print("chosen:", rows[0][2], f"({-rows[0][0]}/{n} balanced, mean catch {rows[0][1]:.2f} s)")
    check_defaults()


if __name__ == "__main__":
    main()
