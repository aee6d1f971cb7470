"""Swing up from a start state of your choice and look at the result.

    $ python examples/own_start_state.py --initial-state=-0.2,0,-pi/2,0,0,0 --duration 5 --figure run.png
    Trajectory(5001 samples, 5.000 s, stop_reason='duration', 7 mode switches, final mode 'balance')
      t =   0.000 s  approach   E2 = -0.6151 J
      t =   1.998 s  hold       E2 = 0.6016 J
      t =   1.999 s  drive_ccw  E2 = 0.6016 J
      t =   2.330 s  brake      E2 = 0.6154 J
      t =   2.331 s  hold       E2 = 0.6138 J
      t =   2.332 s  coast      E2 = 0.6138 J
      t =   3.227 s  balance    E2 = 0.6138 J
    balanced at the end: True; LQR from 3.227 s; peaks |u1| 68 N, |u2| 24.8 N·m, |x| 0.2 m
    wrote run.png
    $ python examples/own_start_state.py --initial-state "0.1,0,pi/2,0,pi,0"

The state is (x, ẋ, θ1, θ̇1, θ2, θ̇2): θ1 from the horizontal (upright π/2), θ2 relative to link 1
(upright 0); angles may be written with pi. The same as
`dipc simulate --initial-state ... --duration ... --figure ...`.
"""

from __future__ import annotations

import argparse
import math

import dipc
import dipc.metrics
import dipc.plot
from dipc.scenario import default_scenario, parse_state


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--initial-state", default="0.1,0,pi/2,0,pi,0",
                    help="x,xd,th1,th1d,th2,th2d (default: link 2 hanging below an upright link 1)")
    ap.add_argument("--duration", type=float, default=8.0, help="simulated time [s]")
    ap.add_argument("--figure", help="also save the overview figure (.png, .svg, .pdf)")
    args = ap.parse_args(argv)

    try:
        start = parse_state(args.initial_state)
    except dipc.DipcError as exc:  # a bad state gets a one-line message, not a traceback
        raise SystemExit(f"error: {exc}") from None
    scenario = default_scenario().replace(initial_state=start, duration=args.duration,
                                          description="own start state")
    traj = scenario.run()
    print(traj)  # Trajectory(… samples, … s, stop_reason=…, … mode switches, final mode …)
    for switch in traj.mode_switches():
        print(f"  t = {switch.time:7.3f} s  {switch.data['mode']:<10} E2 = {switch.data['E2']:.4f} J")
    m = dipc.metrics.summary(traj)
    tb = m["t_balance"]
    print(f"balanced at the end: {m['success']}; LQR from "
          f"{'never' if math.isnan(tb) else f'{tb:.3f} s'}; peaks |u1| {m['max_abs_u1']:.3g} N, "
          f"|u2| {m['max_abs_u2']:.3g} N·m, |x| {m['max_abs_x']:.3g} m")
    if args.figure:
        dipc.plot.overview(traj, args.figure)
        print(f"wrote {args.figure}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
