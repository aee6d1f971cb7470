"""Coulomb friction at the DIPC's passive joint 2 under the ``realistic`` profile (issue 21).

40 random starts at rest (``random_starts(80, seed)[:40]`` of :mod:`benchmarks.realistic_random`,
seed 20261217: x in ±0.15 m, θ1 over a full turn, θ2 in [−π, π), rates 0), 15 s each; a run
succeeds when it is caught at least 2 s before the end, runs to the end and both links end
within 0.05 rad of upright (``realistic_random.balanced``). The rig's joint-2 Coulomb friction
is set to each value asked; ``--known`` tells the controller (``friction_joint2``), ``--both``
puts the same Coulomb friction at joint 1 (the controller compensating it: ``friction_joint1``),
``--locked`` adds the catch for a sticking joint 2 and its pumping (:data:`LOCKED`),
``--slip-aware`` that catch with its push's hysteresis and torque hold (:data:`SLIP_AWARE`),
``--kick`` those and the drive's kick that breaks a stuck joint 2 loose (:data:`KICKED`);
``--seeds`` sums several seeds' starts (the docs use the benchmark's seed and 1–4).

    python benchmarks/friction_joint2.py --coulomb 0.01 0.05            # the controller unaware
    python benchmarks/friction_joint2.py --coulomb 0.05 --both --known  # the issue's target
    python benchmarks/friction_joint2.py --coulomb 0.05 --both --known --locked
    python benchmarks/friction_joint2.py --coulomb 0.05 --both --known --slip-aware
    python benchmarks/friction_joint2.py --coulomb 0.05 --both --known --kick --seeds 20261217 1 2 3 4
    python benchmarks/friction_joint2.py --pendubot                     # DFKI's C.1, impulse
    python benchmarks/friction_joint2.py --balance --coulomb 0.01 0.02 0.03 0.04 0.05
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from realistic_random import DURATION, balanced, random_starts  # noqa: E402

import dipc  # noqa: E402
from dipc.boxes import load  # noqa: E402
from dipc.runs import simulate_many_plant  # noqa: E402

SEED = 20261217
N_AT_REST = 40
#: the catch for a sticking joint 2 (SwingUpConfig.lock_angle, lock_align: the locked plant's
#: LQR within 0.3 rad, link 2 pushed back within 0.03 rad) and maneuvers of 0.4 rad (alpha),
#: which break the stiction near hanging where the paper's 0.2 do not (docs/real-data.md)
LOCKED = {"lock_angle": 0.3, "lock_align": 0.03, "alpha": 0.4}
#: and the push's hysteresis (on down to 0.02 rad) and the hold of the locked catch's joint
#: torque within 0.7·c (lock_release, lock_hold: issue 21, docs/real-data.md)
SLIP_AWARE = {**LOCKED, "lock_release": 0.02, "lock_hold": 0.7}
#: and the drive's kick: in Case I a still link 2's joint is asked for 2·c, so that a link 2
#: stuck near hanging breaks loose; the locked catch only where the joint holds link 2 over
#: ±0.15 rad of upright (0.05 N·m: 0.22 rad; 0.02: 0.087, where the full LQR catches), its
#: joint torque held within 0.5·c, and where the locked LQR asks more, the locked LQR
#: designed with (τ2/0.05 N·m)² and the cart's weights ×10 (SwingUpConfig.drive_kick,
#: lock_band, lock_bound_torque: issue 21, docs/real-data.md, "The drive's kick"); the catch
#: entered at V ≤ 1.2 instead of 1, and the cart counted home within 3 cm instead of the
#: box's 1 cm (catch_level, x_tol: docs/real-data.md, "The catch's level")
KICKED = {**SLIP_AWARE, "drive_kick": 2.0, "lock_band": 0.15, "lock_hold": 0.5,
          "lock_bound_torque": 0.05, "catch_level": 1.2, "x_tol": 0.03}


def run(c2: float, *, both: bool = False, known: bool = False, n: int = N_AT_REST,
        seed: int = SEED, duration: float = DURATION, locked: bool = False,
        slip_aware: bool = False, kick: bool = False, **rig_changes) -> np.ndarray:
    """The success of each of ``n`` starts at rest with joint-2 Coulomb friction ``c2``."""
    rig = load("realistic").sim_config().rig
    coul = list(rig.coulomb)
    coul[2] = c2
    if both:
        coul[1] = c2
    kw = {"rig": dataclasses.replace(rig, coulomb=tuple(coul), **rig_changes)}
    if kick:
        kw.update(KICKED)
    elif locked or slip_aware:
        kw.update(SLIP_AWARE if slip_aware else LOCKED)
    if both:
        kw["friction_joint1"] = (c2, 0.0)
    if known:
        kw["friction_joint2"] = (c2, 0.0)
    x0 = random_starts(2 * n, seed)[:n]
    res = dipc.simulate_many(x0, duration, seed=seed, profile="realistic", **kw)
    return balanced(res, duration)


#: near upright (x, ẋ, θ1, θ̇1, θ2, θ̇2): the catch alone, whatever the swing-up
NEAR_UPRIGHT = np.array([[0, 0, np.pi / 2 + 0.02, 0, 0.01, 0], [0, 0, np.pi / 2 - 0.05, 0, 0.1, 0.5],
                         [0, 0, np.pi / 2, 0, 0.3, -2.0], [0, 0, np.pi / 2 + 0.2, 0, 0.5, -4.0]])


def balance(c: float, seed: int = 1) -> dict:
    """The catch from :data:`NEAR_UPRIGHT` for 8 s under ``realistic`` with Coulomb ``c`` at both
    joints (joint 1 compensated, joint 2 known)."""
    rig = load("realistic").sim_config().rig
    kw = {"rig": dataclasses.replace(rig, coulomb=(rig.coulomb[0], c, c)),
          "friction_joint1": (c, 0.0), "friction_joint2": (c, 0.0)}
    return dipc.simulate_many(NEAR_UPRIGHT, 8.0, seed=seed, profile="realistic", **kw)


def pendubot(known: bool, *, n: int = N_AT_REST, seed: int = SEED,
             preset: str = "dfki_c1_model_1_0", settings: dict | None = None) -> np.ndarray:
    """DFKI's success of ``impulse`` on the pendubot with DFKI's C.1 model 1.0 (rotor inertia,
    joint friction b·θ̇ + cf·atan(kf·θ̇): cf2 = 0.12 N·m, saturating at cf2·π/2 = 0.19 N·m) as
    plant and model, under the ``dfki`` box's limits and settings (500 Hz, |τ1| ≤ 6 N·m, 10 s),
    from ``n`` random starts at rest (θ1, θ2 uniform over a full turn, seeded); success the
    plant's (caught and held to the end); ``known``: the controller's energy budget knows
    joint 2's friction as Coulomb cf2·π/2 and viscous b2; ``settings``: changes of the box's
    settings (benchmarks/impulse_pendubot.py's named rows)."""
    from dipc.core.registry import plant as registered_plant

    pl = registered_plant("pendubot")
    par = pl.preset(preset)
    rng = np.random.default_rng(seed)
    x0 = np.zeros((n, 4))
    x0[:, 0] = rng.uniform(-np.pi, np.pi, n)
    x0[:, 2] = rng.uniform(-np.pi, np.pi, n)
    box = load("dfki")   # its [sim] and [settings], given one by one (the box's u1_max is
    kw = {**box.settings, **(settings or {}), "control_rate": box.sim["control_rate"],
          "substeps": box.sim["substeps"], "u_max": (box.sim["u1_max"],)}  # (the plant's u_max)
    if known:
        kw["friction_passive"] = (par.cf2 * np.pi / 2, par.b2)
    # dipc.runs.simulate_many_plant, not dipc.simulate_many: the latter drops ``params`` on its
    # way to another plant (it would run the default dfki_c1, without friction)
    res = simulate_many_plant(x0, box.duration, plant="pendubot", controller="impulse",
                              params=par, seed=seed, **kw)
    return np.asarray(res["success"], dtype=bool)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--coulomb", type=float, nargs="+", default=[0.0, 0.01, 0.02, 0.05, 0.1])
    ap.add_argument("--both", action="store_true", help="the same Coulomb friction at joint 1")
    ap.add_argument("--known", action="store_true", help="the controller knows joint 2's friction")
    ap.add_argument("--locked", action="store_true",
                    help="the catch for a sticking joint 2 and its pumping (LOCKED)")
    ap.add_argument("--slip-aware", action="store_true",
                    help="the locked catch with the push's hysteresis and the torque hold (SLIP_AWARE)")
    ap.add_argument("--kick", action="store_true",
                    help="the slip-aware catch and the drive's kick (KICKED)")
    ap.add_argument("-n", type=int, default=N_AT_REST)
    ap.add_argument("--seed", type=int, default=SEED)
    ap.add_argument("--seeds", type=int, nargs="+", help="instead of --seed: these, summed")
    ap.add_argument("--pendubot", action="store_true",
                    help="instead: the pendubot's impulse under DFKI's C.1 model 1.0, unaware and aware")
    ap.add_argument("--balance", action="store_true",
                    help="instead: the catch from 4 starts near upright, Coulomb at both joints")
    args = ap.parse_args(argv)
    if args.balance:
        for c in args.coulomb:
            r = balance(c)
            print(f"both joints {c:g} N·m: largest |x| {np.round(r['max_abs_x'], 2).tolist()} m, "
                  f"stop {r['stop_reason'].tolist()}", flush=True)
        return 0
    if args.pendubot:
        for known in (False, True):
            ok = pendubot(known, n=args.n, seed=args.seed)
            print(f"pendubot C.1 model 1.0, friction {'known' if known else 'unknown'}: "
                  f"{int(ok.sum())}/{ok.size} ({100 * ok.mean():.0f} %)", flush=True)
        return 0
    print("| joint-2 Coulomb [N·m] | joint 1 too | known | locked catch | success |")
    print("|---|---|---|---|---|")
    yes = {True: "yes", False: "no"}
    lock = "kick" if args.kick else "slip-aware" if args.slip_aware else yes[args.locked]
    for c in args.coulomb:
        ok = np.concatenate([run(c, both=args.both, known=args.known, n=args.n, seed=s,
                                 locked=args.locked, slip_aware=args.slip_aware, kick=args.kick)
                             for s in (args.seeds or [args.seed])])
        print(f"| {c:g} | {yes[args.both]} | {yes[args.known]} | {lock} "
              f"| {int(ok.sum())}/{ok.size} ({100 * ok.mean():.0f} %) |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
