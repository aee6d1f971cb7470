"""Hardening 0.2: the real-time step, the Gymnasium environments and the Python API refuse
what they cannot serve, in one line, and a refused sample changes nothing.

Truth: a refused sample is a sample never taken, so a loop that saw a glitch must give the
very commands of a twin loop that never saw it; sizes come from the documented limits
(dipc.sim.LIMITS); the seeded noise stream of an episode from a twin episode.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import dipc
from dipc import realtime
from dipc.realtime import FAULT, Realtime, RealtimeController
from dipc.rig import Rig

Y = np.array([0.0, 1.45, -2.09])     # the positions (x, θ1, θ2)
DT = 1e-3
MAX_TIME_GAP = getattr(realtime, "MAX_TIME_GAP", 1.0)


def _rig_rt(estimator, **kw):
    return Realtime(dipc.SwingUpController(dipc.PAPER), "dipc",
                    rig=Rig(encoder_counts=4096.0, estimator=estimator), **kw)


@pytest.mark.parametrize("estimator", ["observer", "difference"])
@pytest.mark.parametrize("glitch", [1.0, 1000.0])
def test_one_encoder_glitch_is_one_fault_and_changes_nothing(estimator, glitch):
    """The issue's scenario: y, then y with θ1 off by the glitch, then good samples. The glitch
    is FAULT with zero inputs, and every later sample gets the command of a twin loop that
    never saw it (it used to give 8360 N / −7e27 N and then NaN estimates and FAULT for ever)."""
    rt, twin = _rig_rt(estimator), _rig_rt(estimator)
    assert rt.step_at(0.0, Y) == twin.step_at(0.0, Y)
    memory = rt.memory.copy()
    assert rt.step_at(DT, Y + [0.0, glitch, 0.0]) == (0.0, 0.0, FAULT)
    np.testing.assert_array_equal(rt.memory, memory)
    for k in range(2, 8):
        got, want = rt.step_at(k * DT, Y), twin.step_at(k * DT, Y)
        assert got == want and got[2] != FAULT
        np.testing.assert_array_equal(rt.estimate, twin.estimate)
    assert np.all(np.isfinite(rt.estimate)) and abs(rt.estimate[3]) < 1.0


@pytest.mark.parametrize("estimator", ["observer", "difference"])
def test_a_real_motion_within_the_plausible_rate_is_served(estimator):
    """The rule is a rate: a move of 0.09 rad in 1 ms (90 rad/s, under the 100 rad/s default)
    is served; 0.3 rad in the next 1 ms is refused, and served 5 ms later (60 rad/s since the
    last accepted sample), the estimator carried over the refused samples: the difference's
    rate is then the mean rate since the last accepted sample, 0.3 rad / 5 ms."""
    rt = _rig_rt(estimator)
    assert rt.rate_limits == (10.0, 100.0, 100.0)
    rt.step_at(0.0, Y)
    assert rt.step_at(DT, Y + [0.0, 0.09, 0.0])[2] != FAULT
    assert rt.step_at(2 * DT, Y + [0.0, 0.39, 0.0])[2] == FAULT      # 300 rad/s
    assert rt.step_at(6 * DT, Y + [0.0, 0.39, 0.0])[2] != FAULT      # 60 rad/s
    if estimator == "difference":
        assert rt.estimate[3] == pytest.approx(0.3 / (5 * DT), rel=1e-9)
    assert rt.step_at(7 * DT, Y + [0.0, 0.39, 0.0])[2] != FAULT


def test_an_implausible_estimate_is_a_fault_with_the_estimator_restored():
    """A jump within its slack (two encoder steps) whose difference is a rate beyond the
    coordinate's plausible rate: the estimate is refused, and the loop goes on as its twin."""
    rt, twin = (_rig_rt("difference", rate_limits=(10.0, 1.0, 1.0)) for _ in range(2))
    rt.step_at(0.0, Y), twin.step_at(0.0, Y)
    step = 2 * math.pi / 4096
    assert rt.step_at(DT, Y + [0.0, 1.5 * step, 0.0]) == (0.0, 0.0, FAULT)   # 2.3 rad/s > 1
    assert rt.step_at(2 * DT, Y) == twin.step_at(2 * DT, Y)


@pytest.mark.parametrize("bad", [(1.0, 1.0), (0.0, 1.0, 1.0), ("1", 1.0, 1.0), 5.0])
def test_rate_limits_are_validated(bad):
    with pytest.raises(dipc.StateError, match="rate_limits = .*3 numbers > 0"):
        _rig_rt("observer", rate_limits=bad)


@pytest.fixture(scope="module")
def rtc():
    r = RealtimeController(dipc.PAPER)
    r.warm_up()
    return r


@pytest.mark.parametrize("t2", [0.5 - 1e-3, 0.5 + MAX_TIME_GAP + 1e-3, 1e9])
def test_step_at_refuses_time_going_back_or_jumping(rtc, t2):
    start = np.array(dipc.PAPER_START)
    for r, y in ((rtc, start), (_rig_rt("observer"), Y)):
        r.reset()
        r.step_at(0.5, y)
        memory = r.memory.copy()
        with pytest.raises(dipc.StateError, match=r"t = .*not before the last step's time 0\.5 s"):
            r.step_at(t2, y)
        np.testing.assert_array_equal(r.memory, memory)
        assert r.step_at(0.5 + 1e-3, y)[-1] != FAULT    # the run goes on
        r.reset()
        assert r.step_at(t2, y)[-1] != FAULT              # a new run starts at any time


@pytest.mark.parametrize("bad", [np.ones(6, dtype=bool), [True] * 6, ["1.5"] * 6,
                                 ("0", "0", "1.5", "0", "0", "0"), [0.0] * 5 + [False]])
def test_booleans_and_strings_are_not_measurements(rtc, bad):
    rtc.reset()
    with pytest.raises(dipc.StateError, match="measured_state"):
        rtc.step(bad)
    with pytest.raises(dipc.StateError, match="measured_state"):
        rtc.step_at(0.0, bad)
    rt = _rig_rt("observer")
    with pytest.raises(dipc.StateError, match="measured_state"):
        rt.step_at(0.0, bad[-3:])


@pytest.mark.parametrize("bad", [object(), "lqr", None])
def test_realtime_refuses_what_is_not_a_controller(bad):
    with pytest.raises(dipc.StateError, match="controller = .*compiled"):
        Realtime(bad)


def test_realtime_refuses_what_is_not_a_plant():
    with pytest.raises(dipc.DipcError, match="plant"):
        Realtime(dipc.SwingUpController(dipc.PAPER), plant=object())
