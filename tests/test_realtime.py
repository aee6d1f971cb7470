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


# ---- malformed and implausible measurements (issue 14, item 2) ---------------------------------

@pytest.mark.parametrize("bad", [START[:5].copy(), np.append(START, 1.0), np.zeros((6, 6)),
                                 ["a"] * 6, (0.0,) * 5, 5.0, None],
                         ids=["5 numbers", "7 numbers", "6x6", "strings", "tuple of 5", "scalar",
                              "None"])
def test_a_malformed_measurement_is_refused_and_changes_nothing(rt, bad):
    """The kernel reads six entries without bounds checks: anything but six numbers must be
    refused before it runs (a 5-array used to read a sixth value from past its end)."""
    rt.reset()
    rt.step(START)
    before, t_next = rt.memory.copy(), rt.time
    with pytest.raises(dipc.StateError, match="measured_state .*6 numbers"):
        rt.step(bad)
    with pytest.raises(dipc.StateError, match="measured_state"):
        rt.step_at(0.5, bad)
    np.testing.assert_array_equal(rt.memory, before)
    assert rt.time == t_next


def test_other_forms_of_six_numbers_are_converted_and_nothing_new_is_compiled(rt):
    """A list, a tuple of ints, a strided view: converted to the array the kernel takes (the
    same inputs); no measurement, good or malformed, makes numba compile the kernel again
    (a compile attempt for a 6x6 array took minutes and then failed)."""
    y = np.array([0.01, 0.0, 1.5, 0.1, -0.05, 0.0])
    rt.reset()
    want = rt.step_at(0.25, y)
    sigs = len(rt._step.signatures)
    assert sigs == 2                              # the array of 6 and the tuple of 6 floats
    wide = np.zeros((6, 2))
    wide[:, 0] = y
    for form in (y.tolist(), tuple(y), wide[:, 0]):
        rt.reset()
        assert rt.step_at(0.25, form) == want, type(form)
    rt.reset()
    ref = rt.step_at(0.25, np.array([0, 0, 2.0, 0, 0, 0]))
    for ints in ((0, 0, 2, 0, 0, 0), np.array([0, 0, 2, 0, 0, 0])):
        rt.reset()
        assert rt.step_at(0.25, ints) == ref
    for bad in (np.zeros((6, 6)), ["a"] * 6, [1.0] * 5, np.zeros(6, dtype=complex)):
        with pytest.raises(dipc.StateError, match="measured_state"):
            rt.step(bad)
    assert len(rt._step.signatures) == sigs


@pytest.mark.parametrize("index, value", [(5, 1e10), (2, 1e308), (3, 1e10), (0, 1e10), (1, -1e4),
                                          (4, -1e308), (3, 1000.5)])
def test_an_implausible_measurement_is_a_fault(rt, index, value):
    """Finite but physically impossible measurements (beyond MEASUREMENT_LIMITS) give the fault
    state with zero inputs and leave the memory as it was, like a non-finite one."""
    rt.reset()
    rt.step(START)
    before = rt.memory.copy()
    bad = START.copy()
    bad[index] = value
    assert rt.step(bad) == (0.0, 0.0, FAULT)
    assert rt.step_at(0.002, tuple(bad)) == (0.0, 0.0, FAULT)
    np.testing.assert_array_equal(rt.memory, before)


def test_measurements_inside_the_limits_are_served(rt):
    """The limits do not cut into real motion: a fast but plausible state gets a command."""
    rt.reset()
    y = START.copy()
    y[3], y[5] = 50.0, -80.0
    u1, u2, mode = rt.step(y)
    assert mode != FAULT and math.isfinite(u1) and math.isfinite(u2)


def test_a_non_finite_command_is_a_fault_and_restores_the_memory():
    """With the range check switched off, θ1 = 1e308 makes the kernel compute NaN inputs: the
    sample must still end in FAULT with zero inputs and the memory of before the call."""
    r = RealtimeController(P, measurement_limits=(math.inf,) * 6)
    r.step(START)
    before = r.memory.copy()
    bad = START.copy()
    bad[2] = 1e308
    assert r.step(bad) == (0.0, 0.0, FAULT)
    np.testing.assert_array_equal(r.memory, before)
    # and the controller carries on from where it was
    c = SwingUpController(P)
    c(0.0, START)
    assert r.step(START)[:2] == c(1e-3, START)


@pytest.mark.parametrize("limits", [(1.0,) * 5, (1.0, 1.0, 1.0, 1.0, 1.0, 0.0),
                                    (1.0, 1.0, 1.0, 1.0, 1.0, math.nan), ("1",) * 6])
def test_measurement_limits_are_validated(limits):
    with pytest.raises(dipc.StateError, match="measurement_limits"):
        RealtimeController(P, measurement_limits=limits)


@pytest.mark.parametrize("t", [math.nan, math.inf, -1e-3, "0.1", None])
def test_step_at_refuses_a_time_that_is_not_a_finite_time(rt, t):
    rt.reset()
    before = rt.memory.copy()
    with pytest.raises(dipc.StateError, match="t = .*finite time"):
        rt.step_at(t, START)
    np.testing.assert_array_equal(rt.memory, before)


def test_the_tuple_form_is_compiled_only_when_a_tuple_of_floats_arrives():
    """A sealed per-sample kernel is compiled for the array form only (each cold compile of a
    real-time module cost 16–51 s); the first tuple of n floats adds the tuple form, nothing
    else adds any, and the kernel stays closed to every other form."""
    numba = pytest.importorskip("numba")
    from dipc.sim.realtime import _admit_tuple, _seal

    @numba.njit
    def step(ws, t, y):
        return ws[0] + t * y[0] - y[2]

    ws = np.array([1.0, 0.0])
    _seal(step)
    assert len(step.signatures) == 1
    for other in ([1.0, 2.0, 3.0], (1, 2, 3), (1.0, 2.0), np.ones(3), (1.0, "2", 3.0)):
        _admit_tuple(step, 3, other)
    assert len(step.signatures) == 1
    _admit_tuple(step, 3, (0.5, 2.0, 3.0))
    assert len(step.signatures) == 2
    assert step(ws, 2.0, (0.5, 2.0, 3.0)) == 1.0 + 2.0 * 0.5 - 3.0
    _admit_tuple(step, 3, (0.5, 2.0, 3.0))
    assert len(step.signatures) == 2
    with pytest.raises(TypeError):
        step(ws, 2.0, np.zeros((3, 3)))
