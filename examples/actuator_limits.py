"""How the swing-up fares when the actuators saturate: the paper's run at several limits.

    $ python examples/actuator_limits.py
    $ python examples/actuator_limits.py --duration 4 --start "0,0,-pi/2,0,0,0"
    u1_max [N] u2_max [N·m]  balanced  t_balance  |u1| peak  |u2| peak  |x| peak
           inf          inf      True      1.949        280        107    0.0692
          22.3         6.35      True      1.965       22.3       6.35      0.19
            15            4     False      3.010         15          4     0.181
             8            2     False      3.644          8          2     0.113

The simulator clips u1 to ±u1_max [N] and u2 to ±u2_max [N·m] (held over each control period);
the paper reports peaks of 22.3 N and 6.35 N·m for its run.
"""

from __future__ import annotations

import argparse
import math

import dipc.metrics
from dipc.scenario import default_scenario, parse_state

LIMITS = [(math.inf, math.inf), (22.3, 6.35), (15.0, 4.0), (8.0, 2.0)]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=8.0, help="simulated time [s]")
    ap.add_argument("--start", default=None, help="start state x,xd,th1,th1d,th2,th2d")
    args = ap.parse_args(argv)

    base = default_scenario().replace(duration=args.duration)
    if args.start:
        base = base.replace(initial_state=parse_state(args.start))
    print(f"{'u1_max [N]':>10} {'u2_max [N·m]':>12} {'balanced':>9} {'t_balance':>10} "
          f"{'|u1| peak':>10} {'|u2| peak':>10} {'|x| peak':>9}")
    for u1_max, u2_max in LIMITS:
        run = base.with_overrides({"sim.u1_max": u1_max, "sim.u2_max": u2_max})
        m = dipc.metrics.summary(run.run())
        tb = "never" if math.isnan(m["t_balance"]) else f"{m['t_balance']:.3f}"
        print(f"{u1_max:>10g} {u2_max:>12g} {str(m['success']):>9} {tb:>10} "
              f"{m['max_abs_u1']:>10.3g} {m['max_abs_u2']:>10.3g} {m['max_abs_x']:>9.3g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
