"""A 1 kHz hardware loop around the real-time controller, its estimator and its guards.

Replace :class:`SimulatedRig` by your rig's I/O (``read()``: the encoders' positions x [m],
θ1, θ2 [rad] and the time they were latched; ``write(u1, u2)``: the force and torque to
apply; ``stop()``: zero the actuators) and keep the rest:

* the controller of the ``realistic`` profile behind its estimator and delay predictor
  (:class:`dipc.realtime.Realtime` with the profile's rig): positions in, inputs out;
* a **watchdog**: a measurement that is stale (its latch time did not advance) or not finite
  zeroes the inputs and latches the FAULT state, as does a step that returns FAULT;
* **guards**: the cart beyond ``RAIL_GUARD`` or link 1 beyond ``JOINT_GUARD`` of upright
  (once balanced) zeroes the inputs and latches FAULT (the rail's end stops come after);
* **timing**: the cost of each step and the jitter of the loop's period, printed at the end.

Here the "rig" is the DIPC of the realistic profile simulated on dipc's kernels (friction, the
profile's model error drawn once, encoders, the computation delay), fast enough to keep the
1 kHz pace in Python. Run it (60 s by default; ``--duration`` shortens it)::

    $ python examples/hardware_loop.py --duration 6
    hardware loop: 6 s at 1000 Hz, profile realistic (positions in, observer + prediction)
      state at the end: balance, x ~0.0 m, th1 - pi/2 ~0.0 rad, th2 ~0.0 rad; faults: none
      step cost [us]: median ~1.0, p99 ~1.0, max ~1.0
      period [ms]: median ~1.0, p99 ~1.0, max ~1.0 (missed ticks: ~0)
"""

from __future__ import annotations

import argparse
import importlib
import math
import time

import numpy as np

import dipc
from dipc.boxes import load as load_box
from dipc.realtime import FAULT, Realtime
from dipc.sim import SimConfig, swingup_controller

RATE = 1000.0
RAIL_GUARD = 0.28          # m: inside the rail of ±0.3 m
JOINT_GUARD = 0.6          # rad: link 1 off upright once balanced


class SimulatedRig:
    """The plant behind encoders, with the profile's friction and a model error, in place of
    hardware: ``read() -> (t_latched, positions)``, ``write(u1, u2)``, ``stop()``."""

    def __init__(self, box, seed: int = 1):
        from dipc.rig import draw_model_error

        rig = box.sim_config().rig
        plant = dipc.plant("dipc")
        self.k = importlib.import_module(plant.kernels)
        true = draw_model_error(dipc.PAPER, rig.model_error, np.random.default_rng(seed))
        self.p = self.k.param_tuple(true.as_array())
        fr = np.empty(6)
        fr[0::2], fr[1::2] = rig.coulomb, rig.viscous
        self.f = self.k.friction_tuple(fr)
        self.res = rig.resolutions(plant)
        self.lag = rig.actuator_lag[0]
        self.s = tuple(float(v) for v in dipc.PAPER_START)
        self.u = (0.0, 0.0)          # applied (after the actuators' lag)
        self.cmd = (0.0, 0.0)
        self.t = 0.0

    def read(self):
        q = np.array(self.s[0::2])
        q = self.res * np.floor(q / self.res + 0.5)
        return self.t, q

    def write(self, u1, u2):
        self.cmd = (u1, u2)

    def stop(self):
        self.cmd = (0.0, 0.0)

    def advance(self, dt):
        """The plant over one sample (what the real world does between two reads)."""
        sub = 4
        h = dt / sub
        a = 1.0 - math.exp(-h / self.lag)
        for _ in range(sub):
            self.u = tuple(u + a * (c - u) for u, c in zip(self.u, self.cmd, strict=True))
            self.s = self.k.rk4_step_friction(self.p, self.s, self.u, self.f, h)
        self.t += dt


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="a 1 kHz loop around the real-time controller")
    ap.add_argument("--duration", type=float, default=60.0, help="seconds (default 60)")
    args = ap.parse_args(argv)
    if not (math.isfinite(args.duration) and args.duration > 0):
        ap.error(f"--duration = {args.duration}: must be a finite number of seconds > 0")
    box = load_box("realistic")
    over = box.batch_overrides()
    cfg = dipc.SwingUpConfig(**{k: v for k, v in over.items() if k in dipc.SwingUpConfig.__dataclass_fields__})
    ctrl = swingup_controller(dipc.PAPER, cfg, SimConfig(control_rate=RATE, u1_max=over["u1_max"],
                                                         u2_max=over["u2_max"]))
    rig_model = over["rig"]
    rt = Realtime(ctrl, "dipc", rig=rig_model, control_rate=RATE)
    rt.step_at(0.0, np.zeros(3))     # compile (or load) the step before the loop starts
    rt.reset()
    hw = SimulatedRig(box)
    SimulatedRig(box).advance(1e-3)  # (and the simulated rig's integrator)
    dt = 1.0 / RATE
    n = int(round(args.duration * RATE))
    cost = np.empty(n)
    period = np.empty(n)
    fault, last_latch, balanced_once = None, -1.0, False
    mode = 0
    print(f"hardware loop: {args.duration:g} s at {RATE:g} Hz, profile realistic "
          f"(positions in, {rig_model.estimator} + prediction)")
    tick = time.perf_counter()
    prev = tick
    late = 0
    for k in range(n):
        while time.perf_counter() < tick:      # wait for the tick (busy: sleep is too coarse)
            pass
        now = time.perf_counter()
        period[k] = now - prev
        prev = now
        if now - tick > dt:   # a missed tick: count it and start the pace again from now
            late += 1
            tick = now
        t_latch, q = hw.read()
        t0 = time.perf_counter()
        if fault is None:
            if t_latch <= last_latch:
                fault = f"stale measurement at t = {k * dt:.3f} s"
            elif not np.all(np.isfinite(q)):
                fault = f"non-finite measurement at t = {k * dt:.3f} s"
        if fault is None:
            u1, u2, mode = rt.step_at(k * dt, q)
            if mode == FAULT:
                fault = f"the controller refused the sample at t = {k * dt:.3f} s"
            balanced_once |= ctrl.mode_names[mode] == "balance" if mode >= 0 else False
            if abs(q[0]) > RAIL_GUARD:
                fault = f"cart at {q[0]:.3f} m, beyond the guard of {RAIL_GUARD} m"
            elif balanced_once and abs(q[1] - 0.5 * math.pi) > JOINT_GUARD:
                fault = f"link 1 {q[1] - 0.5 * math.pi:.3f} rad off upright after the catch"
        if fault is None:
            hw.write(u1, u2)
        else:
            hw.stop()
        cost[k] = time.perf_counter() - t0
        last_latch = t_latch
        hw.advance(dt)       # (on hardware: the world moves on by itself)
        tick += dt
    s = hw.s
    name = ctrl.mode_names[mode] if mode >= 0 else "fault"
    print(f"  state at the end: {name}, x {s[0]:.3g} m, th1 - pi/2 {s[2] - 0.5 * math.pi:.3g} rad, "
          f"th2 {math.remainder(s[4], 2 * math.pi):.3g} rad; faults: {fault or 'none'}")
    c = cost * 1e6
    p = period[1:] * 1e3
    print(f"  step cost [us]: median {np.median(c):.3g}, p99 {np.percentile(c, 99):.3g}, max {c.max():.3g}")
    print(f"  period [ms]: median {np.median(p):.3g}, p99 {np.percentile(p, 99):.3g}, "
          f"max {p.max():.3g} (missed ticks: {late})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
