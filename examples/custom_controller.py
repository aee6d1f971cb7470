"""Write your own controller and run it through the same simulator, plots and metrics.

    $ python examples/custom_controller.py --duration 2 --figure custom.png
    Trajectory(2001 samples, 2.000 s, stop_reason='duration', 2 mode switches, final mode 'catch')
      t =  0.000 s  hold   E2 = 0.6151 J
      t =  0.203 s  catch  E2 = 0.6152 J
    balanced at the end: True; peaks |u1| 20.5 N, |u2| 11.3 N·m; final state [-0.0041, 0.0103, 1.5718, -0.0007, 0.0006, 0.0005]
    wrote custom.png

A controller is any object with ``reset()``, ``__call__(t, measured_state) -> (u1, u2)``,
``mode_code`` (an int, the current mode) and ``mode_names`` (a tuple of names); the simulator
records each mode switch. This one is the last two steps of the paper's algorithm, written from
scratch: hold the cart at 0 and link 1 upright (computed torque via the inverse dynamics) while
link 2, given exactly E2T of energy, coasts up; catch it with an LQR once inside the catch
region. It runs with ``engine="python"`` (the compiled engine is only for SwingUpController).
"""

from __future__ import annotations

import argparse
import math

import numpy as np
import scipy.optimize

import dipc
import dipc.metrics
import dipc.model
import dipc.plot
from dipc.control import lqr_design


class HoldThenCatch:
    """Mode "hold": cart and link 1 held by PD in computed torque; mode "catch": LQR."""

    mode_names = ("hold", "catch")

    def __init__(self, params: dipc.Params, control_rate: float = 1000.0,
                 catch_level: float = 1.0, wx: float = 6.0, w1: float = 20.0):
        self.params = params
        self.K, self.P = lqr_design(params, control_rate=control_rate)
        self.catch_level, self.wx, self.w1 = catch_level, wx, w1
        self.reset()

    def reset(self) -> None:
        self.mode_code = 0

    def error(self, s) -> np.ndarray:
        e = np.array(s, dtype=float) - dipc.model.UPRIGHT
        e[2] = math.remainder(e[2], 2 * math.pi)
        e[4] = math.remainder(e[4], 2 * math.pi)
        return e

    def __call__(self, t, s):
        e = self.error(s)
        if self.mode_code == 0 and e @ self.P @ e <= self.catch_level:
            self.mode_code = 1  # caught: stay in LQR from now on
        if self.mode_code == 1:
            u = -self.K @ e
            return float(u[0]), float(u[1])
        xdd = -self.wx**2 * s[0] - 2 * self.wx * s[1]
        th1dd = -self.w1**2 * e[2] - 2 * self.w1 * s[3]
        u1, u2, _ = dipc.model.inverse_dynamics(self.params, s, xdd, th1dd)
        return u1, u2


def coasting_start(params: dipc.Params, th2: float = -2.2) -> tuple:
    """Link 1 upright and still, link 2 at th2 with just the rate that gives E2 = E2T."""
    def gap(rate):
        return dipc.model.link2_energy(params, (0, 0, math.pi / 2, 0, th2, rate)) - params.E2T
    rate = scipy.optimize.brentq(gap, 0.0, 50.0)
    return (0.0, 0.0, math.pi / 2, 0.0, th2, rate)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=3.0, help="simulated time [s]")
    ap.add_argument("--figure", help="save Fig. 5 of the run (.png, .svg, .pdf)")
    args = ap.parse_args(argv)

    params = dipc.PAPER
    start = coasting_start(params)
    ctrl = HoldThenCatch(params)
    traj = dipc.simulate(params, ctrl, start, args.duration, engine="python")
    print(traj)
    for switch in traj.mode_switches():
        print(f"  t = {switch.time:6.3f} s  {switch.data['mode']:<6} E2 = {switch.data['E2']:.4f} J")
    m = dipc.metrics.summary(traj, params)
    print(f"balanced at the end: {m['success']}; peaks |u1| {m['max_abs_u1']:.3g} N, "
          f"|u2| {m['max_abs_u2']:.3g} N·m; final state {np.round(m['final_state'], 4).tolist()}")
    if args.figure:
        dipc.plot.fig5(traj, args.figure, params=params)
        print(f"wrote {args.figure}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
