"""The real-time controller: the supervisor's kernel behind an allocation-free call.

Truth: dipc.control.SwingUpController (the same kernel through its ordinary interface) and the
recorded inputs of dipc.simulate's compiled closed loop.
"""

from __future__ import annotations

import math
import tracemalloc

import numpy as np
import pytest

import dipc
from dipc.control import SwingUpConfig, SwingUpController
from dipc.realtime import FAULT, RealtimeController

P = dipc.PAPER
START = np.array(dipc.PAPER_START)


@pytest.fixture(scope="module")
def rt():
    r = RealtimeController(P, control_rate=1000.0)
    r.warm_up()
    return r


def test_step_reproduces_the_closed_loop(rt):
    """Fed the states of a compiled run, step() returns that run's inputs and modes exactly."""
    traj = dipc.simulate(P, SwingUpController(P), START, 3.0)
    rt.reset()
    for i in range(len(traj) - 1):
        u1, u2, mode = rt.step(traj.states[i])
        assert (u1, u2) == (traj.inputs[i, 0], traj.inputs[i, 1])
        assert mode == traj.modes[i]
    assert rt.mode == "balance" and rt.maneuvers > 0
    assert rt.time == pytest.approx((len(traj) - 1) * 1e-3)


def test_step_at_and_tuple_measurements_agree_with_swingup_controller(rt):
    cfg = SwingUpConfig(k3=800.0, alpha=0.25, u1_max=80.0)
    r = RealtimeController(P, cfg, control_rate=2000.0)
    c = SwingUpController(P, cfg, control_rate=2000.0)
    rng = np.random.default_rng(4)
    for k in range(400):
        y = START + rng.normal(0, 0.02, 6)
        t = k / 2000.0
        a = r.step_at(t, tuple(float(v) for v in y))
        b = c(t, y)
        assert a[:2] == b and a[2] == c.mode_code


def test_reset_starts_over(rt):
    rt.reset()
    first = [rt.step(START) for _ in range(5)]
    rt.reset()
    again = [rt.step(START) for _ in range(5)]
    assert first == again and rt.time == pytest.approx(5e-3)


def test_non_finite_measurement_is_a_fault_with_zero_inputs(rt):
    rt.reset()
    rt.step(START)
    before = rt.memory.copy()
    bad = START.copy()
    bad[3] = math.nan
    assert rt.step(bad) == (0.0, 0.0, FAULT)
    np.testing.assert_array_equal(rt.memory, before)


def test_no_allocation_per_call(rt):
    y = START.copy()
    rt.reset()
    for _ in range(200):  # settle numba's dispatcher caches
        rt.step(y)
    tracemalloc.start()
    try:
        base, _ = tracemalloc.get_traced_memory()
        for _ in range(20000):
            rt.step(y)
        now, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert now - base < 1024      # nothing kept
    assert peak - base < 4096     # and nothing but a result tuple in flight


def test_check_state():
    assert RealtimeController.check_state([0, 0, 1, 0, 0, 0]).dtype == np.float64
    with pytest.raises(dipc.DipcError, match="measured_state"):
        RealtimeController.check_state([1.0, 2.0])
