"""The closed loop's stages alone (``dipc/loop/_stages.py``), each against what it is meant to
do, run as plain Python (``py_func``: no compile of the loop)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dipc.loop import _stages as st
from dipc.rig import RC_HEAD, RC_LAG, blocks


def _py(name):
    return getattr(st, name).py_func


def _state(a):
    return tuple(float(v) for v in a)


def test_sense_shows_the_state_of_delay_samples_ago_plus_its_noise():
    """A ring of delay + 1 rows: at sample k the measurement is the state of sample k − delay
    (the start before that), plus that sample's noise row."""
    sense = _py("sense")
    delay, n = 3, 4
    states = [np.full(n, 10.0 * k) for k in range(9)]
    noise = np.arange(9 * n, dtype=float).reshape(9, n) * 1e-3
    hist, y = np.zeros((delay + 1, n)), np.empty(n)
    for k, s in enumerate(states):
        sense(k, _state(s), hist, y, delay, noise)
        np.testing.assert_array_equal(y, states[max(k - delay, 0)] + noise[k])
    sense(2, _state(states[2]), np.zeros((1, n)), y, 0, np.zeros((0, n)))
    np.testing.assert_array_equal(y, states[2])          # no delay, no noise: the state


def test_encoders_round_each_position_to_its_count_and_leave_the_rates():
    encoders = _py("encoders")
    rc = np.zeros(RC_HEAD + 2)
    rc[RC_HEAD:RC_HEAD + 2] = (0.01, 0.0)                # the second coordinate: no encoder
    y = np.array([0.1234, 5.5555, -0.0351, 7.7777])
    encoders(y, rc, 2)
    np.testing.assert_allclose(y, [0.12, 5.5555, -0.0351, 7.7777], rtol=0, atol=1e-15)


def test_saturate_limits_each_input_and_tells_a_non_finite_one():
    saturate = _py("saturate")
    u = np.array([5.0, -7.0])
    assert saturate(u, np.array([2.0, 3.0]), 2) and list(u) == [2.0, -3.0]
    u = np.array([math.nan, 1.0])
    assert not saturate(u, np.array([2.0, 3.0]), 2)
    u = np.array([math.inf, 1.0])
    assert saturate(u, np.array([math.inf, 3.0]), 2) is False   # ±inf under no limit: not finite


def test_the_actuators_lag_is_a_first_order_filter():
    """With a held command c from rest, the lag's output after N steps is c·(1 − (1 − a)^N)
    (the closed form of y ← y + a·(c − y)); without a lag it is the command."""
    drive = _py("drive")
    nq, m = 2, 1
    rc = np.zeros(blocks(nq, m)["size"])
    rc[RC_LAG] = 1.0
    a = 0.2
    rc[RC_HEAD + 3 * nq] = a
    ubuf, ul, ua = np.array([1.5]), np.zeros(1), np.zeros(1)
    for _ in range(7):
        drive(0, ubuf, ul, ua, np.array([10.0]), np.zeros((0, 1)), rc, nq)
    assert ua[0] == pytest.approx(1.5 * (1 - (1 - a) ** 7), rel=1e-14)
    rc[RC_LAG] = 0.0
    drive(0, ubuf, ul, ua, np.array([10.0]), np.array([[0.25]]), rc, nq)
    assert ua[0] == 1.75                                  # the command plus its noise


def test_disturb_adds_its_steps_row_and_nothing_past_its_rows():
    """Step k's inputs plus row k of the external torques (one column per input); past the last
    row, and with zero rows, the inputs unchanged."""
    disturb = _py("disturb")
    d, ud = np.array([[0.5, -1.0], [2.0, 3.0]]), np.zeros(2)
    assert disturb(1, (1.0, 1.0), d, ud, _state) == (3.0, 4.0)
    assert disturb(0, (1.0, 1.0), d, ud, _state) == (1.5, 0.0)
    assert disturb(2, (1.0, 1.0), d, ud, _state) == (1.0, 1.0)
    assert disturb(0, (1.0, 1.0), np.zeros((0, 2)), ud, _state) == (1.0, 1.0)


def test_kick_adds_the_pushes_of_its_sample_only():
    kick = _py("kick")
    pushes = np.array([[2.0, 1.0, 0.0], [4.0, 0.0, 2.0], [4.0, 0.5, 0.0]])
    s, ip = (0.0, 0.0), 0
    seen = []
    for k in range(6):
        s, ip = kick(k, s, pushes, ip, np.empty(2), tuple)
        seen.append(s)
    assert seen == [(0.0, 0.0)] * 2 + [(1.0, 0.0)] * 2 + [(1.5, 2.0)] * 2 and ip == 3


def test_the_box_check_names_the_first_bound_crossed_and_a_non_finite_state():
    inside, left_box = _py("inside"), _py("left_box")
    lo, hi = np.array([-1.0, -2.0]), np.array([1.0, 2.0])
    why = np.array([3, 4])
    assert inside((0.5, -1.5), tuple(lo), tuple(hi))
    assert not inside((0.5, math.nan), tuple(lo), tuple(hi))
    assert left_box((0.5, 2.5), lo, hi, why, st.R_DURATION) == 4
    assert left_box((math.nan, 2.5), lo, hi, why, st.R_DURATION) == st.R_NON_FINITE


def test_work_sums_the_power_over_the_actuated_entries():
    add_work = _py("add_work")
    act = np.array([0, 2])
    w = add_work(1.0, (2.0, -3.0), (0.5, 9.0, -1.0, 0.0), (0.0, 0.0, 1.0, 0.0), act)
    assert w == 1.0 + abs(2.0 * 0.5) + abs(-3.0 * -2.0)


def test_settled_wraps_angles_and_refuses_nan():
    settled = _py("settled")
    target, tol = np.array([math.pi / 2, 0.0]), np.array([0.01, 0.01])
    angle = np.array([True, False])
    assert settled((math.pi / 2 + 2 * math.pi, 0.005), target, tol, angle)
    assert not settled((math.pi / 2 + 0.02, 0.0), target, tol, angle)
    assert not settled((math.nan, 0.0), target, tol, angle)


def test_the_catch_is_the_first_sample_in_the_catch_mode():
    note = _py("note_catch")
    peak_s, before = np.array([3.0, 4.0]), np.zeros(2)
    caught, at = note(False, 1, 2, False, 0.1, 1, (math.nan, 0), peak_s, before)
    assert not caught and math.isnan(at[0])
    caught, at = note(False, 2, 2, caught, 0.2, 2, at, peak_s, before)
    assert caught and at == (0.2, 2) and list(before) == [3.0, 4.0]
    peak_s[:] = 9.0
    caught, at = note(False, 2, 2, caught, 0.3, 3, at, peak_s, before)
    assert at == (0.2, 2) and list(before) == [3.0, 4.0]   # still the first entry's
    caught, at = note(False, 0, 2, caught, 0.4, 4, at, peak_s, before)
    assert not caught and math.isnan(at[0])                 # lost: forgotten


def _refcounts(driver, *args):
    """The calls of numba's reference-count helper left in the compiled ``driver`` (which runs a
    stage on every pass of a loop, its arrays the driver's own arguments)."""
    driver(*args)
    return driver.inspect_llvm(driver.signatures[0]).count("call void @NRT_incref")


def _pair(a):
    return (a[0], a[1])


def _stage_drivers():
    """A compiled loop per stage that takes arrays, each calling the stage every pass."""
    from numba import njit  # not cached: the test reads the compiled code

    pair = njit(inline="always")(_pair)

    @njit
    def record(n, out_t, out_s, out_u, out_m):
        nrec = 0
        for k in range(n):
            nrec = st.record(k, 0.1 * k, (1.0, 2.0), (3.0,), k, nrec, 2, out_t, out_s, out_u, out_m)
        return nrec

    @njit
    def saturate(n, u, u_max):
        bad = 0
        for k in range(n):
            u[0] = 1.5 * k
            bad += not st.saturate(u, u_max, 2)
        return bad

    @njit
    def peaks_and_catch(n, peak_s, peak_before):
        caught, at = False, (math.nan, 0)
        for k in range(n):
            st.track_peaks(k > 5, (0.5 * k, -1.0), peak_s)
            caught, at = st.note_catch(False, k % 3, 1, caught, 0.1 * k, k, at, peak_s,
                                       peak_before)
        return at[1]

    @njit
    def kick(n, pushes, kicked):
        s, ip = (0.0, 0.0), 0
        for k in range(n):
            s, ip = st.kick(k, s, pushes, ip, kicked, pair)
        return s[0]

    @njit
    def sense(n, hist, y, noise, rc):
        for k in range(n):
            st.sense(k, (1.0 * k, 2.0), hist, y, 1, noise)
            st.encoders(y, rc, 1)
        return y[0]

    @njit
    def drive(n, ubuf, ul, ua, u_max, unoise, rc):
        for k in range(n):
            st.drive(k, ubuf, ul, ua, u_max, unoise, rc, 1)
        return ua[0]

    @njit
    def disturb(n, dist, ud):
        u = (0.0, 0.0)
        for k in range(n):
            u = st.disturb(k, (1.0, 2.0), dist, ud, pair)
        return u[0]

    @njit
    def left_box(n, lo, hi, why):
        r = 0
        for k in range(n):
            r += st.left_box((0.5 * k, 0.0), lo, hi, why, st.R_DURATION)
        return r

    rc, f = np.zeros(RC_HEAD + 8), np.ones(2)
    return {"record": (record, 6, np.zeros(9), np.zeros((9, 2)), np.zeros((9, 1)),
                       np.zeros(9, np.int64)),
            "saturate": (saturate, 4, np.zeros(2), f),
            "track_peaks, note_catch": (peaks_and_catch, 9, np.zeros(2), np.zeros(2)),
            "kick": (kick, 5, np.array([[2.0, 1.0, 0.0]]), np.empty(2)),
            "sense, encoders": (sense, 4, np.zeros((2, 2)), np.zeros(2), np.zeros((0, 2)), rc),
            "drive": (drive, 3, f, np.zeros(2), np.zeros(2), f, np.zeros((0, 2)), rc),
            "disturb": (disturb, 4, np.ones((2, 2)), np.zeros(2)),
            "left_box": (left_box, 4, -f, f, np.array([3, 4]))}


def test_stages_handed_arrays_every_sample_leave_no_reference_counting():
    """numba takes a reference to each array handed to an inlined stage; unless the stage's
    last block uses it (``held``), the loop calls the refcount helper twice per array and
    sample (7 % of the swing-up's instructions, issue 20). Compiled in a loop of its own, no
    stage leaves one such call."""
    numba = pytest.importorskip("numba")
    if numba.config.DISABLE_JIT:
        pytest.skip("numba's JIT is off")
    left = {name: _refcounts(*d) for name, d in _stage_drivers().items()}
    assert left == dict.fromkeys(left, 0)
