"""The catch when joint 2 sticks: the LQR of the locked plant (issue 21).

The truth here is the locked plant derived independently of the code: the straight body of
link 1 and link 2 (link 2 rigid on link 1) on the cart, with total mass Mt, first moment
S = m1·d1 + m2·(l1 + d2) and inertia J = I1 + m1·d1² + I2 + m2·(l1 + d2)² about joint 1; its
Lagrange equations linearized at the upright (θ1 = π/2 + φ) are Mt·ẍ − S·φ̈ = u1 and
J·φ̈ − S·ẍ − S·g·φ = u2. Link 2's angular momentum about the (accelerating) joint 2 gives the
torque link 1 must exert on it to keep it aligned: τ = (J2 + m2·d2·l1)·φ̈ − m2·d2·ẍ −
m2·g·d2·φ, J2 = I2 + m2·d2².
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

import dipc
from dipc.controllers.albahkali.control import DEFAULT_R, lqr_design
from dipc.controllers.albahkali.locked import lock_shift, locked_design, locked_model

P = dipc.PAPER
Q = (22.222222222222222, 1.0, 25.0, 0.25, 25.0, 0.04)   # the realistic box's lqr_q


def _independent(P=P):
    """(A, B, T) of the straight locked body on the cart, from the equations above."""
    mt = P.m0 + P.m1 + P.m2
    s = P.m1 * P.d1 + P.m2 * (P.l1 + P.d2)
    j = P.I1 + P.m1 * P.d1**2 + P.I2 + P.m2 * (P.l1 + P.d2) ** 2
    minv = np.linalg.inv(np.array([[mt, -s], [-s, j]]))
    acc_phi = minv @ np.array([0.0, s * P.g])          # (ẍ, φ̈) per unit φ
    a = np.zeros((4, 4))
    a[0, 1] = a[2, 3] = 1.0
    a[[1, 3], 2] = acc_phi
    b = np.zeros((4, 2))
    b[[1, 3], :] = minv
    j2 = P.I2 + P.m2 * P.d2**2

    def tau(xdd, phidd, phi):
        return (j2 + P.m2 * P.d2 * P.l1) * phidd - P.m2 * P.d2 * xdd - P.m2 * P.g * P.d2 * phi
    t = np.zeros(6)
    t[2] = tau(acc_phi[0], acc_phi[1], 1.0)
    t[4:] = [tau(minv[0, k], minv[1, k], 0.0) for k in range(2)]
    return a, b, t


def test_the_locked_model_is_the_rigid_body_on_a_cart():
    """A and B from the plant's linearization with θ̈2 = 0 equal the straight body's; the
    friction torque the constraint needs (T, as it enters the passive row −f) is minus the
    torque link 1 exerts on link 2."""
    a, b, t = locked_model(P)
    ai, bi, ti = _independent()
    np.testing.assert_allclose(a, ai, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(b, bi, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(t[0], -ti, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("torque_ref, cart", [(math.inf, 1.0), (0.1, 3.0), (0.01, 1.0), (0.05, 10.0)])
def test_the_locked_gain_is_the_lqr_of_the_independent_locked_plant(torque_ref, cart):
    """The continuous design: the cross-weighted LQR (cost eᵀQe + uᵀRu + (τ/torque_ref)²) of
    the independent model, solved here with SciPy's Riccati solver."""
    a, b, t = _independent()
    w = 1.0 / torque_ref**2
    te, tu = t[None, :4], t[None, 4:]
    qm = np.diag(np.array(Q[:4]) * (cart, cart, 1.0, 1.0)) + w * te.T @ te
    rm = np.diag(DEFAULT_R) + w * tu.T @ tu
    nm = w * te.T @ tu
    p = scipy.linalg.solve_continuous_are(a, b, qm, rm, s=nm)
    k = np.linalg.solve(rm, b.T @ p + nm.T)
    got = locked_design(P, Q, DEFAULT_R, None, torque_ref, cart)
    np.testing.assert_allclose(got, k, rtol=1e-8, atol=1e-8)


def test_the_full_lqr_on_the_locked_plant_is_unstable_and_the_locked_lqr_is_not():
    """The diagnosis: with link 2 stuck, the full LQR's gain (its x, ẋ, θ1, θ̇1 columns) leaves
    the locked plant a pole far in the right half plane; the locked design's are all left.
    Weighing the joint-2 torque is what keeps link 2 stuck: with it, 0.05 rad of link 1 or
    0.1 m of cart asks under 0.05 N·m of joint 2; without it, 0.05 rad of link 1 over 0.2."""
    a, b, t = _independent()
    k_full, _ = lqr_design(P, Q, DEFAULT_R, None)
    assert np.linalg.eigvals(a - b @ k_full[:, :4]).real.max() > 50.0
    k = locked_design(P, Q, DEFAULT_R, None, 0.1, 3.0)
    assert np.linalg.eigvals(a - b @ k).real.max() < -1.0
    tau = t[:4] - t[4:] @ k
    assert abs(tau[0]) * 0.1 < 0.05 and abs(tau[2]) * 0.05 < 0.05
    tau_unweighted = t[:4] - t[4:] @ locked_design(P, Q, DEFAULT_R, None, math.inf, 3.0)
    assert abs(tau_unweighted[2]) * 0.05 > 0.2


def test_the_catch_gains_hold_every_plant_of_the_model_error_box():
    """The diagnosis of the lost catches under ``realistic``'s ±10 % model error (issue 21,
    docs/real-data.md, "The catch's level"): the locked gain and the bound gain, designed on the
    model, leave each of 200 plants drawn as the rig draws them (dipc.sim.rig.draw_model_error)
    stable as the independent locked body, every pole left of -2 1/s; so a gain made robust over the box
    has no linear instability to remove (the catches are lost to the joint's stick-slip)."""
    from dipc.sim.rig import draw_model_error

    gains = [locked_design(P, Q, DEFAULT_R, None, 0.1, 3.0),      # lock_torque, lock_cart
             locked_design(P, Q, DEFAULT_R, None, 0.05, 10.0)]    # the --kick bound gain
    rng = np.random.default_rng(20261224)
    worst = -math.inf
    for _ in range(200):
        a, b, _t = _independent(draw_model_error(P, 0.1, rng))
        for k in gains:
            worst = max(worst, np.linalg.eigvals(a - b @ k).real.max())
    assert worst < -2.0   # the model's own: -4.4 and -3.9 1/s; the drawn plants' slowest -3.1


def test_lock_shift_puts_the_centre_of_mass_over_joint_1():
    """(m1·d1 + m2·l1)·cos θ1 + m2·d2·cos(θ1 + θ2) = 0 to first order: Δθ1 = shift·θ2 with
    shift = −m2·d2 / (m1·d1 + m2·l1 + m2·d2)."""
    want = -P.m2 * P.d2 / (P.m1 * P.d1 + P.m2 * P.l1 + P.m2 * P.d2)
    assert lock_shift(P) == pytest.approx(want, rel=1e-9)


@pytest.mark.parametrize("field, bad", [("lock_angle", -0.1), ("lock_rate", math.nan),
                                        ("lock_torque", 0.0), ("lock_cart", -1.0),
                                        ("lock_release", -0.01), ("lock_hold", math.inf)])
def test_bad_lock_settings_are_refused_naming_the_field(field, bad):
    with pytest.raises(dipc.ConfigError, match=field):
        dipc.SwingUpConfig(**{field: bad})


def _balance(lock_angle: float):
    """8 s of balance from near upright (link 2 bent 0.1 rad and slipping), 0.05 N·m of
    Coulomb friction at joint 2, exact sensing, the rail at ±0.3 m."""
    from dipc.rig import Rig

    cfg = dipc.SwingUpConfig(friction_joint2=(0.05, 0.0), lock_angle=lock_angle)
    ctrl = dipc.SwingUpController(P, cfg, control_rate=1000.0)
    start = (0.0, 0.0, 0.5 * math.pi - 0.05, 0.0, 0.1, 0.5)
    return dipc.simulate(P, ctrl, start, 8.0,
                         dipc.SimConfig(rig=Rig(coulomb=(0.0, 0.0, 0.05)), rail=0.3))


def test_the_locked_catch_holds_where_the_full_lqr_runs_into_the_rail():
    assert _balance(0.0).stop_reason == "rail_limit"
    tr = _balance(0.3)
    assert tr.stop_reason == "duration"
    assert np.abs(tr.states[:, 0]).max() < 0.3
    assert abs(tr.final_state[2] - 0.5 * math.pi) < 0.05


def test_without_known_joint_2_friction_the_lock_changes_nothing():
    """A joint that is not known to stick is never locked: the balance is the full LQR's, bit
    for bit (with 0 N·m the locked law had taken all 40 random starts of the benchmark)."""
    from dipc.rig import Rig

    start = (0.0, 0.0, 0.5 * math.pi - 0.05, 0.0, 0.1, 0.5)
    runs = []
    for lock in (0.0, 0.3):
        ctrl = dipc.SwingUpController(P, dipc.SwingUpConfig(lock_angle=lock), control_rate=1000.0)
        runs.append(dipc.simulate(P, ctrl, start, 1.0,
                                  dipc.SimConfig(rig=Rig(coulomb=(0.0, 0.0, 0.05)), rail=0.3)))
    np.testing.assert_array_equal(runs[0].states, runs[1].states)


# ---- the joint-2 torque the lock needs (locked_friction) and the push's hysteresis ----------

def _chain_locked_torque(par, s, u):
    """The friction torque f (the passive row's −f) that keeps θ̈2 = 0 under u, from the SymPy
    chain's M and h (dipc.plants.chain, generated: another derivation than the hand-written
    eqs. (3)–(4) the kernel uses): the cart's and link 1's rows with θ̈2 = 0 give (ẍ, θ̈1),
    the passive row then the torque."""
    from dipc.plants.generated import dipc as chain

    m, h = chain.mass_bias.py_func(tuple(par), tuple(s))
    mm = np.array([[m[0], m[1], m[2]], [m[1], m[3], m[4]], [m[2], m[4], m[5]]])
    acc = np.linalg.solve(mm[:2, :2], np.asarray(u) - np.array(h[:2]))
    return -(mm[2, :2] @ acc + h[2])


def _params_with_cart_friction():
    import dataclasses

    return dataclasses.replace(P, b0=0.7)


def test_locked_friction_is_the_torque_that_keeps_link_2_stuck():
    """At random states with link 2 at rest on link 1 (θ̇2 = 0) and random inputs: the kernel's
    f equals the chain's, and its gradient the chain's change of f per unit input (f is
    affine in u), with the model's cart friction b0 in the cart's row."""
    from dipc.controllers.albahkali._core import locked_friction

    par = _params_with_cart_friction()
    pa = par.as_array()
    rng = np.random.default_rng(21)
    for _ in range(50):
        x, xd, th1, th1d, th2 = rng.uniform(-1, 1), rng.uniform(-2, 2), rng.uniform(-4, 4), \
            rng.uniform(-5, 5), rng.uniform(-np.pi, np.pi)
        u = rng.uniform(-10, 10, 2)
        s = (x, xd, th1, th1d, th2, 0.0)
        f, d1, d2 = locked_friction(pa, x, xd, th1, th1d, th2, u[0], u[1])
        want = _chain_locked_torque(pa, s, u)
        assert f == pytest.approx(want, rel=1e-10, abs=1e-12)
        g = [_chain_locked_torque(pa, s, u + e) - want for e in np.eye(2)]
        np.testing.assert_allclose([d1, d2], g, rtol=1e-7, atol=1e-10)


def test_locked_friction_near_upright_is_minus_the_straight_bodys_torque():
    """Near the upright (θ1 = π/2 + φ, link 2 straight and stuck, at rest), the kernel's
    nonlinear torque is −τ of the independent straight body on the cart (the module's text:
    link 2's angular momentum about the accelerating joint 2), to first order in φ and u."""
    from dipc.controllers.albahkali._core import locked_friction

    _, _, ti = _independent()
    for phi, u1, u2 in [(1e-6, 0.0, 0.0), (0.0, 1e-5, 0.0), (0.0, 0.0, 1e-5), (-1e-6, 3e-6, -2e-6)]:
        f, _, _ = locked_friction(P.as_array(), 0.0, 0.0, 0.5 * math.pi + phi, 0.0, 0.0, u1, u2)
        lin = -(ti[2] * phi + ti[4] * u1 + ti[5] * u2)
        assert f == pytest.approx(lin, rel=1e-4, abs=1e-15)


def _align_cfg(release, hold=0.0, c=0.05, align=0.03):
    from dipc.controllers.albahkali import _core as cc

    cfg = np.zeros(cc.N_CFG)
    cfg[cc.C_FC_2], cfg[cc.C_ALIGN], cfg[cc.C_RELEASE], cfg[cc.C_HOLD] = c, align, release, hold
    cfg[cc.C_U1_MAX] = cfg[cc.C_U2_MAX] = math.inf
    return cfg


def _pushes(release, angles):
    """Whether the locked catch pushes link 2 back at each θ2 of ``angles`` in turn (link 2 at
    rest on link 1, link 1 upright), and the torque it then asks of joint 2."""
    from dipc.controllers.albahkali import _core as cc

    cfg = _align_cfg(release)
    cs = np.zeros(cc.N_STATE)
    out = []
    pa = P.as_array()
    for th2 in angles:
        y = (0.0, 0.0, 0.5 * math.pi, 0.0, th2, 0.0)
        cfg[cc.C_KL:cc.C_KL + 8] = 0.0          # no locked LQR: the push alone
        u1, u2 = cc.slip_aware_inputs(pa, cfg, cs, y, th2)
        out.append((abs(u1) + abs(u2) > 0.0, cc.locked_friction(pa, *y[:5], u1, u2)[0]))
    return out


def test_the_push_once_begun_goes_on_down_to_lock_release():
    """lock_release 0.01: link 2 coming back from 0.04 rad is pushed at 0.04 and still at
    0.02 (within lock_align, 0.03), no more at 0.005, and not again at 0.02 on the way out;
    each push asks the joint for 1.5 times its Coulomb level, against θ2 (a slip back)."""
    got = _pushes(0.01, [0.04, 0.02, 0.005, 0.02, 0.04])
    assert [p for p, _ in got] == [True, True, False, False, True]
    for (pushed, f), th2 in zip(got, [0.04, 0.02, 0.005, 0.02, 0.04], strict=True):
        if pushed:
            assert f == pytest.approx(-math.copysign(1.5 * 0.05, th2), rel=1e-9)


def test_the_hold_keeps_the_locked_catchs_joint_torque_within_lock_hold_times_c():
    """lock_hold 0.7: inputs that would ask joint 2 for more than 0.7·c are moved along the
    torque's gradient to exactly ±0.7·c (so that link 2 stays stuck); smaller ones are kept."""
    from dipc.controllers.albahkali import _core as cc

    pa = P.as_array()
    cfg = _align_cfg(0.0, hold=0.7)
    y = (0.0, 0.0, 0.5 * math.pi + 0.05, 0.0, 0.0, 0.0)
    for u1, u2 in [(20.0, 0.0), (-20.0, 1.0), (0.0, 0.0)]:
        f, d1, d2 = cc.locked_friction(pa, *y[:5], u1, u2)
        v1, v2 = cc.holding_inputs(cfg, f, d1, d2, u1, u2)
        g = cc.locked_friction(pa, *y[:5], v1, v2)[0]
        assert abs(f) > 0.035 or (v1, v2) == (u1, u2)
        assert abs(g) == pytest.approx(min(abs(f), 0.7 * 0.05), rel=1e-9)
