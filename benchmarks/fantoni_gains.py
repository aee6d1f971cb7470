"""The seeded gain search of the pendubot's ``fantoni`` baseline (docs/generalization.md, "The
pendubot leaderboard").

The law depends on the ratios of its gains only (τ is a ratio of sums each linear in them), so
k_e = 1 and :data:`N_CANDIDATES` seeded draws (:func:`candidates`) span k_d as a multiple of its
lower bound k_e·(E_top − E_bottom)/min G1 (:func:`dipc.controllers.fantoni.denominator_bound`),
k_p/k_d and k_v/k_d (log-uniform in :data:`RANGES`), the catch level and the catch LQR's R.
Each candidate runs from each of :data:`N_STARTS` seeded
starts near hanging (θ1 = −π/2 ± 0.1 rad, θ2 ± 0.1 rad, rates ± 0.1 rad/s, seed
:data:`SEARCH_SEED`): not the dfki box's start (hanging at rest), which the search never runs.
Each run is the dfki box's (500 Hz, one RK4 step per sample, |τ1| ≤ 6 N·m, 10 s, dfki_c1).
Stage 1 ranks the combinations by the starts whose final state is within dfki's robustness
tolerance of upright (:func:`dipc.dfki._final_ok`), then by the mean catch time; stage 2 runs the
best :data:`N_FINAL` again with their records and picks the highest mean dfki score
(:func:`dipc.dfki.evaluate`). Run: ``python benchmarks/fantoni_gains.py`` (4,160 runs, 1–2 min
on two cores once compiled).
"""

from __future__ import annotations

import math
import time

import numpy as np

from dipc import benchmark as B
from dipc import dfki
from dipc.boxes import load
from dipc.controllers.fantoni import denominator_bound
from dipc.core.registry import plant
from dipc.runs import simulate_many_plant

SEARCH_SEED, N_STARTS, N_FINAL = 5, 10, 16
#: the starts' spread about hanging at rest: angles ± [rad], rates ± [rad/s]
START_SPREAD = (0.1, 0.1)
#: the candidates: N_CANDIDATES seeded draws (CANDIDATE_SEED), each ratio log-uniform in its range
N_CANDIDATES, CANDIDATE_SEED = 400, 6
RANGES = {"kd_ratio": (1.05, 4.0), "kp_kd": (0.03, 3.0), "kv_kd": (0.003, 1.0)}
CATCH_LEVELS, R_CHOICES = (3.0, 5.0, 8.0), (0.3, 1.0, 3.0)


def search_starts(seed: int = SEARCH_SEED, n: int = N_STARTS) -> np.ndarray:
    """Seeded starts near hanging (θ1, θ̇1, θ2, θ̇2), none of them the box's start."""
    rng = np.random.default_rng(seed)
    a, w = START_SPREAD
    s = np.column_stack([-0.5 * math.pi + rng.uniform(-a, a, n), rng.uniform(-w, w, n),
                         rng.uniform(-a, a, n), rng.uniform(-w, w, n)])
    assert not np.any(np.all(np.isclose(s, plant("pendubot").start), axis=1))
    return s


def candidates(bound: float) -> list:
    """The :data:`N_CANDIDATES` seeded settings (k_d = kd_ratio × ``bound``)."""
    rng = np.random.default_rng(CANDIDATE_SEED)
    out = []
    for _ in range(N_CANDIDATES):
        c = {k: float(np.exp(rng.uniform(np.log(lo), np.log(hi)))) for k, (lo, hi) in RANGES.items()}
        kd = c["kd_ratio"] * bound
        out.append({"k_e": 1.0, "k_d": kd, "k_p": c["kp_kd"] * kd, "k_v": c["kv_kd"] * kd,
                    "catch_level": float(rng.choice(CATCH_LEVELS)),
                    "r": [float(rng.choice(R_CHOICES))]})
    return out


def _run(starts, settings: list, box, params, trajectories=None):
    rs = box.sim_config()
    x0 = np.concatenate([starts] * len(settings))
    kw = {k: [s[k] for s in settings for _ in starts] for k in settings[0]}
    return simulate_many_plant(x0, box.duration, plant="pendubot", controller="fantoni",
                               params=params, control_rate=rs.control_rate, substeps=rs.substeps,
                               u_max=list(rs.u_max), trajectories=trajectories, **kw)


def main() -> None:
    box = load("dfki")
    pl = plant(box.plant)
    params = pl.preset(dfki.PRESET)
    g1, drop = denominator_bound(pl, params)
    starts = search_starts()
    combos = candidates(drop / g1)
    t0 = time.perf_counter()
    r = _run(starts, combos, box, params)
    n = len(starts)
    print(f"stage 1: {len(combos) * n} runs ({len(combos)} combinations × {n} starts, seed "
          f"{SEARCH_SEED}) in {time.perf_counter() - t0:.0f} s")
    ok = dfki._final_ok(r["final_state"]).reshape(len(combos), n)
    tc = np.where(ok, r["t_catch"].reshape(len(combos), n), np.nan)
    mean_tc = np.array([np.nanmean(row) if np.isfinite(row).any() else math.inf for row in tc])
    order = sorted(range(len(combos)), key=lambda j: (-ok[j].sum(), mean_tc[j]))[:N_FINAL]
    best = [combos[j] for j in order]
    r2 = _run(starts, best, box, params, trajectories=1)
    recs = B.records(r2, ("pump", "balance"), box, "fantoni", box.plant)
    scores = np.array([dfki.evaluate(t, params)["score"] for t in recs]).reshape(len(best), n)
    for j, s, sc in zip(order, best, scores, strict=True):
        print(f"  {ok[j].sum():2d}/{n} upright, mean catch {mean_tc[j]:.2f} s, mean dfki score "
              f"{sc.mean():.3f}: {s}")
    pick = int(np.argmax(scores.mean(axis=1)))
    print("chosen:", best[pick], f"(mean dfki score {scores[pick].mean():.3f})")


if __name__ == "__main__":
    main()
