"""The ``trajopt`` baseline from the paper's start and from hanging, in each shipped box, with
each objective (docs/comparison.md, "The trajectory-optimization baseline").

For every (box, start, objective): the plan — solved in a fresh cache, so the solve time is a
solve's (building the NLP and IPOPT; the first one also pays for deriving the SymPy chain,
about 1 s here) — its length T, its peak |u1|, |u2| and cart travel, and the closed loop in that
box (10 s at 1 kHz, the benchmark's run): balanced or why not, its peaks and travel. Minimum
time needs input limits, so it is not run in the ideal box. Run:
``python benchmarks/trajopt_boxes.py`` (about a minute on two cores once compiled; pass
``--knots N`` or ``--horizon S`` to change those settings).
"""

from __future__ import annotations

import argparse
import os
import tempfile

import numpy as np

import dipc
from dipc import benchmark as B
from dipc.boxes import NAMED_STARTS
from dipc.boxes import load as load_box
from dipc.controllers import trajopt as T
from dipc.runs import RunSettings, simulate_plant


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--knots", type=int, default=None)
    ap.add_argument("--horizon", type=float, default=None)
    args = ap.parse_args()
    extra = {k: v for k, v in (("knots", args.knots), ("horizon", args.horizon)) if v is not None}
    pl = dipc.plant("dipc")
    with tempfile.TemporaryDirectory() as cache:
        os.environ["DIPC_TRAJOPT_CACHE"] = cache
        print("box         start    objective  solved  solve [s]  T [s]  plan |u1|, |u2|, |x|"
              "     closed loop: result     |u1|, |u2|, |x|")
        for name in ("ideal", "paper", "restricted"):
            box = load_box(name)
            lim = box.limits()
            sim = box.sim_config()
            lo, hi = sim.th1_limits
            joints = {"joint1": (lo, hi)} if np.isfinite([lo, hi]).any() else {}
            rs = RunSettings(u_max=(sim.u1_max, sim.u2_max), rail=sim.rail, joint_limits=joints)
            for start in ("paper", "hanging"):
                s0 = NAMED_STARTS[start]
                if not box.inside(s0):
                    continue
                for objective in ("effort", "time"):
                    if objective == "time" and not np.isfinite([sim.u1_max, sim.u2_max]).all():
                        continue
                    own = {**B._limits_settings("trajopt", lim), "plan_start": list(s0),
                           "objective": objective, **extra}
                    if objective == "time":
                        own.setdefault("horizon", 5.0)
                    traj = simulate_plant(pl, "trajopt", s0, 10.0, settings=rs,
                                          controller_settings_=own)
                    c = traj.scenario["controller"]
                    m = traj.scenario["metrics"]
                    # the plan itself (from the cache the run just filled)
                    plan, _ = T.planned(pl, pl.params, T.TrajoptSettings(
                        **{k: (tuple(v) if k == "plan_start" else v) for k, v in own.items()}))
                    pu = np.max(np.abs(plan.inputs), axis=0)
                    px = np.max(np.abs(plan.states[:, 0]))
                    result = "balanced" if m["success"] else f"failed ({traj.stop_reason})"
                    if not plan.solved:
                        result += f"; IPOPT: {plan.status}"
                    print(f"{name:<11} {start:<8} {objective:<10} {str(c['solved']):<7} "
                          f"{c['solve_time']:>8.2f}  {c['T']:>5.2f}  {pu[0]:6.2f} {pu[1]:5.2f} "
                          f"{px:6.3f}   {result:<24} {np.nanmax(np.abs(traj.inputs[:, 0])):6.2f} "
                          f"{np.nanmax(np.abs(traj.inputs[:, 1])):5.2f} "
                          f"{np.nanmax(np.abs(traj.states[:, 0])):6.3f}")


if __name__ == "__main__":
    main()
