"""The realistic profile from random starts at rest or moving (the "Hardening 0.2" check): 60
seeded random starts plus 7 named ones, 15 s each under ``profile="realistic"``; a run is
*balanced* when the catch came at least 2 s before the end, the run reached the end and both
links end within 0.05 rad of upright. The goal: ≥ 95 %.

    python benchmarks/realistic_random.py                 # both seeds, with and without the fix
    python benchmarks/realistic_random.py --seed 7        # one seed
    python benchmarks/realistic_random.py --wide          # and 2 × 670 more (seeds 100 … 109, 200 … 209)

The random starts, drawn from ``numpy.random.default_rng(seed)`` in this order: the cart x
uniform in ±0.15 m, θ1 uniform over a full turn about upright, θ2 uniform in [−π, π), θ̇1 in
±1 rad/s and θ̇2 in ±5 rad/s; the first 30 at rest (their rates set to 0), the last 30 moving.
The rig's draws (model error) of the batch come from the same seed. The named starts:
:data:`NAMED`. Each lost run is printed with what the check needs to find the cause: its stop
reason, catch time, the number of times the catch was lost, and its final angles.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

import dipc

DURATION = 15.0
CAUGHT_BEFORE_END = 2.0    # s
UPRIGHT_TOL = 0.05         # rad
N_RANDOM = 60
SEEDS = (20261217, 7)      # the benchmark's seed, and a held-out one
HALF_PI = 0.5 * math.pi
#: the named starts (x, ẋ, θ1, θ̇1, θ2, θ̇2)
NAMED = {
    "paper": tuple(float(v) for v in dipc.PAPER_START),
    "hanging": (0.0, 0.0, -HALF_PI, 0.0, 0.0, 0.0),
    "near upright": (0.0, 0.0, HALF_PI + 0.1, 0.0, -0.1, 0.0),
    "link 2 hanging under link 1 up": (0.0, 0.0, HALF_PI, 0.0, math.pi, 0.0),
    "link 1 hanging, link 2 up": (0.0, 0.0, -HALF_PI, 0.0, math.pi, 0.0),
    "hanging, cart at the edge": (0.15, 0.0, -HALF_PI, 0.0, 0.0, 0.0),
    "hanging, moving": (-0.15, 0.0, -HALF_PI, 1.0, 0.0, 5.0),
}


def random_starts(n: int, seed: int) -> np.ndarray:
    """(n, 6) starts (see the module's text); the first n // 2 at rest."""
    rng = np.random.default_rng(seed)
    s = np.zeros((n, 6))
    s[:, 0] = rng.uniform(-0.15, 0.15, n)
    s[:, 2] = rng.uniform(-HALF_PI, 3 * HALF_PI, n)
    s[:, 4] = rng.uniform(-math.pi, math.pi, n)
    s[:, 3] = rng.uniform(-1.0, 1.0, n)
    s[:, 5] = rng.uniform(-5.0, 5.0, n)
    s[: n // 2, 3] = s[: n // 2, 5] = 0.0
    return s


def starts(seed: int) -> tuple[list[str], np.ndarray]:
    """(names, (N_RANDOM + 7, 6) starts): the random ones, then :data:`NAMED`."""
    names = [f"random {i}" for i in range(N_RANDOM)] + list(NAMED)
    return names, np.vstack([random_starts(N_RANDOM, seed), np.array(list(NAMED.values()))])


def balanced(res, duration: float = DURATION) -> np.ndarray:
    """The check's test of each run (the module's text)."""
    fin = np.asarray(res["final_state"], dtype=float)
    up1 = np.abs((fin[:, 2] - HALF_PI + math.pi) % (2 * math.pi) - math.pi) < UPRIGHT_TOL
    up2 = np.abs((fin[:, 4] + math.pi) % (2 * math.pi) - math.pi) < UPRIGHT_TOL
    early = np.asarray(res["t_balance"], dtype=float) <= duration - CAUGHT_BEFORE_END
    ended = np.asarray(res["stop_reason"]).astype(str) == "duration"
    return up1 & up2 & early & ended


def check(seed: int, duration: float = DURATION, **overrides) -> dict:
    """The check on one seed: the batch's results, the names and starts, and ``ok``."""
    names, x0 = starts(seed)
    res = dipc.simulate_many(x0, duration, seed=seed, profile="realistic", **overrides)
    return {"names": names, "starts": x0, "res": res, "ok": balanced(res, duration)}


def report(seed: int, out: dict) -> None:
    ok, res = out["ok"], out["res"]
    print(f"seed {seed}: {int(ok.sum())} of {ok.size} balanced ({100 * ok.mean():.1f} %)")
    for i in np.flatnonzero(~ok):
        fin = res["final_state"][i]
        print(f"  lost: {out['names'][i]} start {np.round(out['starts'][i], 3).tolist()} "
              f"stop {res['stop_reason'][i]} t_balance {res['t_balance'][i]:.3f} "
              f"lost {int(res['n_lost'][i])} maneuvers {int(res['maneuvers'][i])} "
              f"drains {int(res['drains'][i])} max|x| {res['max_abs_x'][i]:.3f} "
              f"final th1 {fin[2]:.3f} th2 {fin[4]:.3f} x {fin[0]:.3f}")


#: the profile as shipped; without the cart's doubled LQR weight; and as it was before the
#: check (the approach waiting for rest, the default weights)
VARIANTS = {"profile": {}, "profile with the default LQR weights": {"lqr_q": dipc.control.DEFAULT_Q},
            "before: the approach waiting for rest, the default LQR weights": {
                "approach_brake": False, "lqr_q": dipc.control.DEFAULT_Q}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, action="append", help="a seed (default: both of SEEDS)")
    ap.add_argument("--wide", action="store_true",
                    help="also seeds 100 … 109 and 200 … 209 (670 runs each), totals only")
    args = ap.parse_args(argv)
    for name, kw in VARIANTS.items():
        print(f"{name}:")
        for seed in args.seed or SEEDS:
            report(seed, check(seed, **kw))
        for lo in (100, 200) if args.wide else ():
            ok = np.concatenate([check(s, **kw)["ok"] for s in range(lo, lo + 10)])
            print(f"seeds {lo} … {lo + 9}: {int(ok.sum())} of {ok.size} balanced "
                  f"({100 * ok.mean():.1f} %)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
