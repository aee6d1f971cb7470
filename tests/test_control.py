"""The control laws of Sec. IV against the constraints they are built to satisfy."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal

import dipc
from dipc import control, model
from dipc.control import BrakeController
from dipc.errors import ConfigError

P = dipc.PAPER


def random_states(rng, n, th1_lo=-math.pi, th1_hi=math.pi):
    s = rng.uniform([-1, -2, th1_lo, -5, -math.pi, -15], [1, 2, th1_hi, 5, math.pi, 15], (n, 6))
    return s


def case1_residuals(params, s, k1, k2, u):
    """(23) and (21) evaluated on the accelerations the plant actually gets from u."""
    xdd, t1dd, t2dd = model.forward_dynamics(params, s, u)
    c1, c2, s2 = math.cos(s[2]), math.cos(s[4]), math.sin(s[4])
    w = s[3] + s[5]
    r23 = xdd + k2 * s[1]
    r21 = (params.d2 * (t1dd + t2dd) * c2 - params.d2 * w * w * s2 + params.g * c1
           - k1 * params.l1 * t1dd)
    return r23, r21, (abs(xdd) + abs(t1dd) + abs(t2dd) + 1.0)


@pytest.mark.parametrize("k1,k2", [(1.0, 1.0), (0.3, 5.0), (4.0, 0.5), (-2.0, 1.0)])
def test_case1_inputs_satisfy_21_and_23(k1, k2):
    rng = np.random.default_rng(1)
    for s in random_states(rng, 300):
        u = control.case1_inputs(P, s, k1=k1, k2=k2)
        r23, r21, scale = case1_residuals(P, s, k1, k2, u)
        assert abs(r23) < 1e-9 * scale
        assert abs(r21) < 1e-9 * scale


@pytest.mark.parametrize("k2,k3", [(1.0, 1000.0), (3.0, 50.0)])
def test_case2_inputs_satisfy_23_and_31(k2, k3):
    rng = np.random.default_rng(2)
    for s in random_states(rng, 300):
        u = control.case2_inputs(P, s, k2=k2, k3=k3)
        xdd, t1dd, _ = model.forward_dynamics(P, s, u)
        assert abs(xdd + k2 * s[1]) < 1e-9 * (1 + abs(k2 * s[1]))
        assert abs(t1dd + k3 * s[3]) < 1e-9 * (1 + abs(k3 * s[3]))


def _a12_inverse(params, s):
    return np.linalg.inv(model.mass_matrix(params, s[2], s[4]))[0, 1]


def test_closed_forms_agree_with_direct_solve_where_a12_inverse_is_not_small():
    rng = np.random.default_rng(3)
    checked = 0
    for s in random_states(rng, 400):
        if abs(_a12_inverse(P, s)) < 0.2:  # (29)-(33) divide by a^12 (ERRATA 9)
            continue
        checked += 1
        d = control.case1_inputs(P, s, k1=1.0, k2=1.0)
        c = control.case1_inputs_closed(P, s, k1=1.0, k2=1.0)
        assert np.allclose(c, d, rtol=1e-8, atol=1e-8)
        d2 = control.case2_inputs(P, s, k2=1.0, k3=1000.0)
        c2 = control.case2_inputs_closed(P, s, k2=1.0, k3=1000.0)
        assert np.allclose(c2, d2, rtol=1e-8, atol=1e-8)
    assert checked > 100


def test_printed_n4_breaks_constraint_21():
    """ERRATA 4: with a²² in the denominator of N4 the closed form no longer satisfies (21)."""
    rng = np.random.default_rng(4)
    worst = 0.0
    for s in random_states(rng, 200, th1_lo=1.2, th1_hi=1.9):
        u = control.case1_inputs_closed(P, s, printed_n4=True)
        _, r21, scale = case1_residuals(P, s, 1.0, 1.0, u)
        worst = max(worst, abs(r21) / scale)
        u = control.case1_inputs_closed(P, s, printed_n4=False)
        _, r21, scale = case1_residuals(P, s, 1.0, 1.0, u)
        assert abs(r21) < 1e-9 * scale
    assert worst > 1e-2


def test_case1_acceleration_denominator_never_vanishes():
    """ERRATA 9: for k1 > 0 (and for the drain gain k1 < −m2·d2²/a33) Case I is regular."""
    j2 = P.I2 + P.m2 * P.d2**2
    for k1 in (1e-3, 1.0, -2.0, -(P.m2 * P.d2**2 / j2) - 1e-3):
        for th2 in np.linspace(-math.pi, math.pi, 721):
            den = P.l1 * (k1 + P.m2 * P.d2**2 * math.cos(th2) ** 2 / j2)
            assert abs(den) > 0
            s = (0.0, 0.0, 1.3, 0.0, th2, 2.0)
            assert np.all(np.isfinite(control.case1_accelerations(P, s, k1=k1)))


def test_approach_law_has_no_singularity_at_horizontal_link1():
    from dipc import _control_core as cc

    c = dipc.SwingUpController(P)
    for th1 in (0.0, math.pi, -math.pi / 2 + 0.01, 1e-12):
        s = (0.2, 0.1, th1, 0.5, 0.7, -3.0)
        u = cc.approach_inputs(c._p, c.cfg, 0.0, *s)
        assert np.all(np.isfinite(u))
        xdd, t1dd, _ = model.forward_dynamics(P, s, u)
        # the law prescribes critically damped (clipped) accelerations of x and θ1
        wx, w1 = c.config.approach_wx, c.config.approach_w1
        want_x = np.clip(-wx * wx * s[0] - 2 * wx * s[1], -c.config.approach_ax_max, c.config.approach_ax_max)
        e1 = math.remainder(th1 - math.pi / 2, 2 * math.pi)
        want_1 = np.clip(-w1 * w1 * e1 - 2 * w1 * s[3], -c.config.approach_a1_max, c.config.approach_a1_max)
        assert xdd == pytest.approx(want_x, abs=1e-9)
        assert t1dd == pytest.approx(want_1, abs=1e-8)


def test_zoh_discretization_matches_scipy_signal():
    a, b = model.linearize(P)
    ad, bd = control.discretize_zoh(a, b, 1e-3)
    ref = scipy.signal.cont2discrete((a, b, np.eye(6), np.zeros((6, 2))), 1e-3, method="zoh")
    assert np.allclose(ad, ref[0], atol=1e-12)
    assert np.allclose(bd, ref[1], atol=1e-12)


def test_lqr_designs_stabilize_and_solve_their_riccati_equations():
    a, b = model.linearize(P)
    q, r = np.diag(control.DEFAULT_Q), np.diag(control.DEFAULT_R)
    k, p = control.lqr_design(P, control_rate=None)
    assert np.all(np.linalg.eigvals(a - b @ k).real < 0)
    res = a.T @ p + p @ a - p @ b @ np.linalg.solve(r, b.T @ p) + q
    assert np.max(np.abs(res)) < 1e-8 * np.max(np.abs(p))
    dt = 1e-3
    kd, pd = control.lqr_design(P, control_rate=1 / dt)
    ad, bd = control.discretize_zoh(a, b, dt)
    assert np.max(np.abs(np.linalg.eigvals(ad - bd @ kd))) < 1
    g = r * dt + bd.T @ pd @ bd
    res_d = ad.T @ pd @ ad - ad.T @ pd @ bd @ np.linalg.solve(g, bd.T @ pd @ ad) + q * dt - pd
    assert np.max(np.abs(res_d)) < 1e-8 * np.max(np.abs(pd))
    # at a fast rate the sampled design approaches the continuous one
    assert np.allclose(kd, k, rtol=0.05, atol=0.05 * np.max(np.abs(k)))


def test_cost_to_go_decreases_along_the_linear_closed_loop():
    a, b = model.linearize(P)
    k, p = control.lqr_design(P, control_rate=None)
    acl = a - b @ k
    rng = np.random.default_rng(5)
    for _ in range(20):
        e = rng.normal(size=6)
        vdot = e @ (acl.T @ p + p @ acl) @ e
        assert vdot < 0


def test_unsafe_control_rate_is_refused_with_the_safe_range():
    with pytest.raises(ConfigError, match="control_rate.*1000"):
        dipc.SwingUpController(P, control_rate=500.0)
    with pytest.raises(ConfigError, match="control_rate"):
        dipc.SwingUpController(P, dipc.SwingUpConfig(k3=2000.0), control_rate=1000.0)
    dipc.SwingUpController(P, dipc.SwingUpConfig(k3=200.0), control_rate=250.0)
    assert control.min_safe_control_rate(1000.0) == 1000.0


def test_sampled_brake_decay_matches_the_safe_rate_rule():
    """At f = k3 the sampled brake is deadbeat; at f < k3/2 it would diverge (why we refuse)."""
    s = (0.0, 0.0, 1.5, 2.0, 0.3, 0.0)
    for f, expect in ((1000.0, "deadbeat"), (2000.0, "halves")):
        u = control.case2_inputs(P, s, k2=1.0, k3=1000.0)
        from dipc import _physics as ph

        nxt = ph.rk4_step(P.as_array(), *s, *u, 1.0 / f)
        ratio = nxt[3] / s[3]
        if expect == "deadbeat":
            assert abs(ratio) < 0.05
        else:
            assert ratio == pytest.approx(0.5, abs=0.05)


@pytest.mark.parametrize("field,value", [("k1", 0.0), ("k3", -1.0), ("alpha", 2.0), ("k1_drain", -0.5),
                                         ("lost_level", 0.5), ("lqr_design", "fuzzy"), ("lqr_r", (1.0, 0.0))])
def test_bad_controller_settings_name_the_field(field, value):
    with pytest.raises(ConfigError, match=field):
        dipc.SwingUpConfig(**{field: value})



@pytest.mark.parametrize("delay", [1, 2, 3])
def test_delay_limit_of_the_sampled_brake_matches_the_plant(delay):
    """With d samples of delay the brake is stable only below k3/f = 2·sin(π/(2(2d+1)));
    the plant, braked through a delayed measurement, decays just below and grows just above."""
    f = 1000.0
    crit = control.max_safe_k3(f, delay)
    s0 = (0.0, 0.0, 1.5, 0.5, 0.3, 0.0)
    sim = dipc.SimConfig(control_rate=f, delay=delay)
    ends = {}
    for k3 in (0.8 * crit, 1.2 * crit):
        tr = dipc.simulate(P, BrakeController(P, k3=k3), s0, 0.5, sim, engine="python")
        late = np.abs(tr.states[-40:, 3])
        ends[k3] = late.max() if tr.stop_reason == "duration" else math.inf
    lo, hi = sorted(ends)
    assert ends[lo] < 0.02 and ends[hi] > 0.5  # (link 2 keeps a small residue through the delay)
    with pytest.raises(ConfigError, match="delay"):
        control.check_control_rate(dipc.SwingUpConfig(k3=1.01 * crit), f, delay)
    control.check_control_rate(dipc.SwingUpConfig(k3=0.99 * crit), f, delay)


def test_simulate_refuses_an_unstable_delayed_brake():
    c = dipc.SwingUpController(P)  # k3 = 1000 at 1 kHz: marginal with one sample of delay
    with pytest.raises(ConfigError, match="delay of 1"):
        dipc.simulate(P, c, dipc.PAPER_START, 1.0, dipc.SimConfig(delay=1))


def test_lqr_config_array_is_what_its_compiled_step_is_given():
    """``LQR.config_array`` (a 0.2 name) is the compiled step's configuration, laid out as the
    step reads it: n, m, the gain row by row, then the plant's own upright target, its angle
    flags and the input that holds the target (zero for the pendubot: gravity is balanced
    there)."""
    c = dipc.controller("lqr", "pendubot")
    pl = dipc.plant("pendubot")
    cfg = c.config_array()
    np.testing.assert_array_equal(cfg, c.compiled().config)
    n, m = pl.n_state, pl.n_input
    assert cfg[:2].tolist() == [n, m] and cfg.size == 2 + n * m + 2 * n + m
    np.testing.assert_array_equal(cfg[2 + n * m:2 + n * m + n], pl.state.target)
    np.testing.assert_array_equal(cfg[2 + n * m + n:2 + n * m + 2 * n], pl.state.angles)
    np.testing.assert_allclose(cfg[-m:], 0.0, atol=1e-12)
    # two inputs (the DIPC) and an input that holds the target: the compiled step read from the
    # packed row gives the Python law u* − K·e (numpy, from K and u* themselves), so a gain
    # packed column by column or an input in the wrong slot fails here
    from dipc.controllers.lqr import LQR, prepare, step_2

    d = LQR(dipc.plant("dipc"), u_eq=[0.3, -0.2])
    ctx, mem = prepare(d.config_array()), np.zeros(1)
    rng = np.random.default_rng(7)
    for y in d.equilibrium + rng.normal(0.0, 0.2, (5, 6)):
        np.testing.assert_allclose(step_2(0.0, y, mem, *ctx), d(0.0, y), rtol=1e-12, atol=1e-12)
