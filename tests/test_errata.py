"""Tests for items 1–7 of docs/errata.md: the printed form FAILS a check that the
corrected form (and dipc) passes. Truth: energy conservation, the Newton–Euler force of
tests/_sympy_model.py, the analytic rate of E2, the constraint (21) itself, A·A⁻¹ = I, and
the paper's own printed E2T together with the lumped-mass construction of the links.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate

import _sympy_model as sm
import dipc
from dipc import _physics, control, model

P = dipc.PAPER
START = np.array([0.0, 0.0, 1.45, 0.0, -2.0 * math.pi / 3.0, 0.0])   # eq. (34)


# ---- ERRATA 1: b1 of (4) ------------------------------------------------------------------

def _printed_b1_rhs(params):
    """The plant with b1 exactly as printed in (4): θ̇2² where (θ̇1 + θ̇2)² belongs."""
    p = params

    def rhs(_t, s):
        _, xd, th1, th1d, th2, th2d = s
        C1, C12, S1, S2, S12 = (math.cos(th1), math.cos(th1 + th2), math.sin(th1),
                                math.sin(th2), math.sin(th1 + th2))
        C2 = math.cos(th2)
        a11 = p.m0 + p.m1 + p.m2
        a12 = -(p.m1 * p.d1 * S1 + p.m2 * p.l1 * S1 + p.m2 * p.d2 * S12)
        a13 = -p.m2 * p.d2 * S12
        a22 = (p.I1 + p.m1 * p.d1 ** 2 + p.I2 + p.m2 * p.d2 ** 2 + p.m2 * p.l1 ** 2
               + 2 * p.m2 * p.l1 * p.d2 * C2)
        a23 = p.I2 + p.m2 * p.d2 ** 2 + p.m2 * p.l1 * p.d2 * C2
        a33 = p.I2 + p.m2 * p.d2 ** 2
        b1 = (-(p.m1 * p.d1 * C1 + p.m2 * p.l1 * C1 + p.m2 * p.d2 * C12) * th1d ** 2
              - p.m2 * p.d2 * C12 * th2d ** 2)                               # as printed
        b2 = -p.m2 * (2 * th1d + th2d) * th2d * p.l1 * p.d2 * S2
        b3 = p.m2 * th1d ** 2 * p.l1 * p.d2 * S2
        g2 = p.m1 * p.g * p.d1 * C1 + p.m2 * p.g * (p.l1 * C1 + p.d2 * C12)
        g3 = p.m2 * p.g * p.d2 * C12
        A = np.array([[a11, a12, a13], [a12, a22, a23], [a13, a23, a33]])
        qdd = np.linalg.solve(A, -np.array([b1, b2 + g2, b3 + g3]))
        return [xd, qdd[0], th1d, qdd[1], th2d, qdd[2]]

    return rhs


def _dipc_rhs(_t, s):
    return model.state_derivative(P, s)


def _energy_drift(rhs, duration=2.0):
    sol = scipy.integrate.solve_ivp(rhs, (0.0, duration), START, method="DOP853", rtol=1e-11,
                                    atol=1e-11, dense_output=True)
    assert sol.success
    ts = np.linspace(0.0, duration, 201)
    e = np.array([sm.total_energy(P, sol.sol(t)) for t in ts])
    return float(np.max(np.abs(e - e[0])))


def test_errata1_printed_b1_breaks_energy_conservation():
    printed = _energy_drift(_printed_b1_rhs(P))
    corrected = _energy_drift(_dipc_rhs)
    assert printed > 0.05, printed          # ERRATA: about 0.2 J in 2 s
    assert corrected < 1e-8, corrected


def test_errata1_lagrange_b1_is_the_corrected_one():
    """The Lagrangian b1 equals the corrected form and differs from the printed one by
    −2·m2·d2·C12·θ̇1·θ̇2 (numerically, on random states and parameter sets)."""
    rng = np.random.default_rng(3)
    for _ in range(100):
        p = sm.random_params(rng)
        s = sm.random_state(rng)
        _, _, th1, th1d, th2, th2d = s
        b1_lagrange = sm.bias_vector(p, s)[0]
        C1, C12 = math.cos(th1), math.cos(th1 + th2)
        corrected = (-(p.m1 * p.d1 + p.m2 * p.l1) * C1 * th1d ** 2
                     - p.m2 * p.d2 * C12 * (th1d + th2d) ** 2)
        printed = (-(p.m1 * p.d1 * C1 + p.m2 * p.l1 * C1 + p.m2 * p.d2 * C12) * th1d ** 2
                   - p.m2 * p.d2 * C12 * th2d ** 2)
        assert math.isclose(b1_lagrange, corrected, rel_tol=1e-12, abs_tol=1e-12)
        assert math.isclose(b1_lagrange - printed, -2 * p.m2 * p.d2 * C12 * th1d * th2d,
                            rel_tol=1e-9, abs_tol=1e-12)


# ---- ERRATA 2: F_y of (6) -----------------------------------------------------------------

def _fy_printed(p, s, acc):
    _, _, th1, th1d, th2, _ = s
    xdd, t1dd, t2dd = acc
    return p.m2 * (-xdd * math.sin(th1 + th2) + p.d2 * (t1dd + t2dd)
                   + p.l1 * (t1dd * math.cos(th2) - th1d ** 2 * math.sin(th2))
                   + p.g * math.cos(th1 + th2))


def _fx_printed(p, s, acc):
    _, _, th1, th1d, th2, th2d = s
    xdd, t1dd, _ = acc
    return p.m2 * (xdd * math.cos(th1 + th2) - p.d2 * (th1d + th2d) ** 2
                   + p.l1 * (t1dd * math.sin(th2) - th1d ** 2 * math.cos(th2))
                   + p.g * math.sin(th1 + th2))


def test_errata2_printed_Fy_disagrees_with_newton_euler():
    rng = np.random.default_rng(4)
    worst_printed = 0.0
    for _ in range(200):
        s = sm.random_state(rng)
        acc = sm.forward_dynamics(P, s, (rng.uniform(-20, 20), rng.uniform(-5, 5)))
        fx_ne, fy_ne = sm.joint_force_link2(P, s, acc)
        fx, fy = model.joint_force_link2(P, s, acc)
        assert abs(fy - fy_ne) <= 1e-10 * max(1.0, abs(fy_ne))
        assert abs(fx - fx_ne) <= 1e-10 * max(1.0, abs(fx_ne))
        # (5) as printed is right: only (6) has the sign error
        assert abs(_fx_printed(P, s, acc) - fx_ne) <= 1e-10 * max(1.0, abs(fx_ne))
        # the printed F_y is off by exactly 2·m2·l1·θ̇1²·S2
        err = _fy_printed(P, s, acc) - fy_ne
        assert math.isclose(err, -2 * P.m2 * P.l1 * s[3] ** 2 * math.sin(s[4]),
                            rel_tol=1e-8, abs_tol=1e-10)
        worst_printed = max(worst_printed, abs(err))
    assert worst_printed > 0.5   # newtons, at |θ̇1| up to 6 rad/s


# ---- ERRATA 3: F of (7) -------------------------------------------------------------------

def _F_printed(p, s, acc):
    """(7) as printed: d2·(θ̇1 + θ̇2)·C2, velocities where accelerations belong."""
    _, _, th1, th1d, th2, th2d = s
    xdd, t1dd, _ = acc
    w = th1d + th2d
    return p.m2 * (-xdd * math.sin(th1) + p.l1 * t1dd + p.g * math.cos(th1)
                   + p.d2 * w * math.cos(th2) - p.d2 * w * w * math.sin(th2))


def test_errata3_F_power_balance_cart_held():
    """With ẋ = 0: Ė2 (analytic d/dt of the symbolic E2) = F·l1·θ̇1 for the corrected F only."""
    rng = np.random.default_rng(5)
    bad = 0
    for _ in range(200):
        s = sm.random_state(rng)
        s[1] = 0.0
        u = (rng.uniform(-20, 20), rng.uniform(-5, 5))
        acc = sm.forward_dynamics(P, s, u)
        e2_rate = sm.link2_energy_rate(P, s, acc)
        F = model.interaction_force(P, s, u=u)
        assert math.isclose(e2_rate, F * P.l1 * s[3], rel_tol=1e-9, abs_tol=1e-10)
        if abs(e2_rate - _F_printed(P, s, acc) * P.l1 * s[3]) > 1e-3:
            bad += 1
    assert bad > 190   # the printed F fails essentially everywhere


def test_errata3_and_8_F_power_balance_cart_moving():
    """With ẋ ≠ 0 (and ẍ ≠ 0): Ė2 = F·l1·θ̇1 + ẋ·F_X (ERRATA 8), F_X from Newton–Euler."""
    rng = np.random.default_rng(6)
    for _ in range(200):
        s = sm.random_state(rng)
        u = (rng.uniform(-20, 20), rng.uniform(-5, 5))
        acc = sm.forward_dynamics(P, s, u)
        F_X = sm.joint_force_inertial(P, s, acc)[0]
        F = model.interaction_force(P, s, accelerations=acc)
        want = sm.link2_energy_rate(P, s, acc)
        assert math.isclose(want, F * P.l1 * s[3] + s[1] * F_X, rel_tol=1e-9, abs_tol=1e-10)


# ---- ERRATA 4: N4 of (29) -----------------------------------------------------------------

def _residual_21_23(params, s, u, k1, k2):
    acc = sm.forward_dynamics(params, s, u)
    w = s[3] + s[5]
    r21 = (params.d2 * (acc[1] + acc[2]) * math.cos(s[4]) - params.d2 * w * w * math.sin(s[4])
           + params.g * math.cos(s[2]) - k1 * params.l1 * acc[1])
    r23 = acc[0] + k2 * s[1]
    return r21, r23


@pytest.mark.parametrize("k1,k2", [(1.0, 1.0), (2.5, 4.0)])
def test_errata4_printed_N4_violates_constraint_21(k1, k2):
    rng = np.random.default_rng(7)
    n_checked = 0
    for _ in range(300):
        s = np.array([rng.uniform(-0.2, 0.2), rng.uniform(-0.5, 0.5),
                      math.pi / 2 + rng.uniform(-0.4, 0.4), rng.uniform(-3, 3),
                      rng.uniform(-math.pi, math.pi), rng.uniform(-6, 6)])
        a_inv = np.linalg.inv(sm.mass_matrix(P, s))
        if abs(a_inv[0, 1]) < 0.5:   # the closed forms divide by a¹² (ERRATA 9)
            continue
        n_checked += 1
        good = control.case1_inputs_closed(P, s, k1, k2)
        printed = control.case1_inputs_closed(P, s, k1, k2, printed_n4=True)
        direct = control.case1_inputs(P, s, k1, k2)
        r21, r23 = _residual_21_23(P, s, good, k1, k2)
        assert abs(r21) < 1e-9 and abs(r23) < 1e-9, (s, r21, r23)
        r21d, r23d = _residual_21_23(P, s, direct, k1, k2)
        assert abs(r21d) < 1e-9 and abs(r23d) < 1e-9
        assert np.allclose(good, direct, rtol=1e-9, atol=1e-9)
        r21p, _ = _residual_21_23(P, s, printed, k1, k2)
        assert abs(r21p) > 1e-3, (s, r21p)
    assert n_checked > 200


# ---- ERRATA 5: A⁻¹ of (25) ----------------------------------------------------------------

def _entries(A):
    return A[0, 0], A[0, 1], A[0, 2], A[1, 1], A[1, 2], A[2, 2]


def _inverse_by_solve_mass(A):
    cols = [_physics.solve_mass(*_entries(A), *e) for e in np.eye(3)]
    return np.array(cols).T


def _inverse_as_ocr_printed(A):
    """(25) read as laid out by the OCR: a11·a33 − a13² in the (1,3) slot and the rows shifted."""
    a11, a12, a13, a22, a23, a33 = _entries(A)
    det = (a11 * (a22 * a33 - a23 ** 2) - a12 * (a12 * a33 - a13 * a23)
           + a13 * (a12 * a23 - a13 * a22))                                   # (26), correct
    m = np.array([[a22 * a33 - a23 ** 2, -(a12 * a33 - a13 * a23), a11 * a33 - a13 ** 2],
                  [-(a12 * a33 - a13 * a23), a11 * a33 - a13 ** 2, -(a11 * a23 - a12 * a13)],
                  [a12 * a23 - a13 * a22, -(a11 * a23 - a12 * a13), a11 * a22 - a12 ** 2]])
    return m / det


def test_errata5_cofactor_inverse_is_the_inverse_and_the_ocr_layout_is_not():
    rng = np.random.default_rng(8)
    for i in range(100):
        params = P if i % 2 == 0 else dipc.Params(**vars(sm.random_params(rng)))
        s = sm.random_state(rng)
        A = sm.mass_matrix(params, s)
        inv = _inverse_by_solve_mass(A)
        assert np.allclose(inv, np.linalg.inv(A), rtol=1e-10, atol=1e-12)
        assert np.allclose(inv @ A, np.eye(3), atol=1e-10)
        assert np.allclose(inv, inv.T, rtol=1e-12, atol=1e-14)
        ocr = _inverse_as_ocr_printed(A)
        assert not np.allclose(ocr @ A, np.eye(3), atol=1e-3)
        assert not np.allclose(ocr, np.linalg.inv(A), rtol=1e-3)


# ---- ERRATA 6: parameters of Sec. VI ------------------------------------------------------

def test_errata6_E2T_needs_l1_0390():
    assert P.l1 == 0.390 and P.l2 == 0.395
    printed_e2t = 0.615087                                        # Sec. VI, printed
    assert abs(P.E2T - printed_e2t) <= 1e-12
    assert abs(P.E2T - P.m2 * P.g * (P.l1 + P.d2)) <= 1e-15
    misread = P.replace(l1=0.395)
    assert abs(misread.E2T - 0.619992) <= 1e-12
    assert abs(misread.E2T - printed_e2t) > 4e-3
    # E2T is also the symbolic E2 of the upright at rest
    up = np.array([0.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0])
    assert abs(sm.link2_energy(P, up) - printed_e2t) <= 1e-12


def _rod_with_lumps(m_rod, length, lumps):
    """Mass, centre of mass from the joint and inertia about it, of a uniform rod plus points."""
    parts = [(m_rod, length / 2, m_rod * length ** 2 / 12)] + [(m, r, 0.0) for m, r in lumps]
    mass = sum(m for m, _, _ in parts)
    com = sum(m * r for m, r, _ in parts) / mass
    inertia = sum(i + m * (r - com) ** 2 for m, r, i in parts)
    return mass, com, inertia


def test_errata6_lumped_rods_reproduce_the_printed_d_and_I_only_with_l1_0390():
    m1, d1, i1 = _rod_with_lumps(0.08, 0.390, [(0.12, 0.390)])
    m2, d2, i2 = _rod_with_lumps(0.08, 0.395, [(0.02, 0.395)])
    assert (m1, m2) == pytest.approx((0.2, 0.1), abs=1e-15)
    # to the precision printed (half a unit in the last printed digit)
    assert abs(d1 - 0.312) < 1e-12 and abs(i1 - 0.0028392) < 1e-12
    assert abs(d2 - 0.237) < 1e-12 and abs(i2 - 0.00166427) < 5e-9
    assert (P.m1, P.d1, P.I1, P.m2, P.d2, P.I2) == pytest.approx((m1, d1, i1, m2, d2, i2), abs=5e-9)
    # with 0.395 read as l1 the printed d1 and I1 do not come out
    _, d1_bad, i1_bad = _rod_with_lumps(0.08, 0.395, [(0.12, 0.395)])
    assert abs(d1_bad - 0.312) > 3e-3 and abs(i1_bad - 0.0028392) > 5e-5


def test_errata6_l2_does_not_enter_the_dynamics():
    rng = np.random.default_rng(9)
    other = P.replace(l2=1.7)
    for _ in range(50):
        s = sm.random_state(rng)
        u = (rng.uniform(-10, 10), rng.uniform(-3, 3))
        assert np.array_equal(model.forward_dynamics(P, s, u), model.forward_dynamics(other, s, u))
        assert np.array_equal(model.mass_matrix(P, s[2], s[4]), model.mass_matrix(other, s[2], s[4]))
        assert model.total_energy(P, s) == model.total_energy(other, s)
        assert model.link2_energy(P, s) == model.link2_energy(other, s)
    assert other.E2T == P.E2T
    # while l1 does enter (the check above could not pass by accident)
    moved = P.replace(l1=0.395)
    s = sm.random_state(rng)
    assert not np.array_equal(model.forward_dynamics(P, s), model.forward_dynamics(moved, s))


# ---- ERRATA 7: (22) is a lower bound; the net gain of one maneuver -------------------------

def _case1_from_rest(k1, k2, s0, duration):
    def rhs(_t, s):
        acc = sm.forward_dynamics(P, s, control.case1_inputs(P, s, k1, k2))
        return [s[1], acc[0], s[3], acc[1], s[5], acc[2]]

    sol = scipy.integrate.solve_ivp(rhs, (0.0, duration), s0, method="DOP853", rtol=1e-11,
                                    atol=1e-12)
    assert sol.success
    return sol.y[:, -1]


@pytest.mark.parametrize("k1", [1.0, 2.0])
def test_errata7_net_gain_of_a_maneuver_exceeds_the_printed_22(k1):
    """A maneuver from rest (Case I with the cart held), then a sudden stop of link 1: the gain
    of E2 is ½·m2·l1²·(k1 + m2·d2²·C2²/(I2 + m2·d2²))·(θ̇1⁻)², above the printed (22)
    ½·k1·m2·l1²·(θ̇1⁻)². Truth: the symbolic E2, and the stop as an impulse through the actuated
    joints only, which keeps the passive row of A·q̇ (a13·ẋ + a23·θ̇1 + a33·θ̇2) unchanged."""
    s0 = np.array([0.0, 0.0, math.pi / 2 - 0.1, 0.0, 0.6, 1.0])
    s = _case1_from_rest(k1, 1.0, s0, 0.2)
    assert abs(s[1]) < 1e-9 and abs(s[3]) > 0.5              # cart held, link 1 moving
    A = sm.mass_matrix(P, s)
    after = s.copy()
    after[3] = 0.0
    after[5] = s[5] + A[1, 2] / A[2, 2] * s[3]               # passive momentum kept
    gain = sm.link2_energy(P, after) - sm.link2_energy(P, s0)
    w2 = s[3] ** 2
    c2 = math.cos(s[4])
    corrected = 0.5 * P.m2 * P.l1 ** 2 * (k1 + P.m2 * P.d2 ** 2 * c2 ** 2
                                          / (P.I2 + P.m2 * P.d2 ** 2)) * w2
    printed = 0.5 * k1 * P.m2 * P.l1 ** 2 * w2
    assert abs(gain - corrected) < 1e-9, (gain, corrected)
    assert gain - printed > 1e-4, (gain, printed)
    # dipc's (19) closes the same balance: Case I's ½(1 + k1)·m2·l1²·θ̇1² plus the stop loss
    assert abs(0.5 * (1 + k1) * P.m2 * P.l1 ** 2 * w2 + model.stop_loss(P, s[4], s[3]) - gain) < 1e-9
