"""dipc.model against an independent Lagrangian / Newton–Euler derivation (tests/_sympy_model.py).

Truth: SymPy derives A, B, G, the energies and the joint force on link 2 from the positions of the
centres of mass alone; the linear solve for q̈ is numpy's, not dipc's cofactor formula. Checked on
hundreds of random states and inputs, for the paper's parameters and for random parameter sets.
"""

from __future__ import annotations

import math
import zlib

import numpy as np
import pytest

import _sympy_model as sm
import dipc
from dipc import model

N_STATES = 200
TOL = 1e-10


def _param_sets():
    rng = np.random.default_rng(1)
    sets = [("PAPER", dipc.PAPER)]
    for i in range(4):
        sets.append((f"random{i}", dipc.Params(**vars(sm.random_params(rng)))))
    return sets


PARAM_SETS = _param_sets()


def _seed(name: str) -> int:
    return zlib.crc32(name.encode())


def _close(a, b, tol=TOL):
    """|a − b| ≤ tol·max(1, |b|) elementwise (relative for large values, absolute near zero)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return np.all(np.abs(a - b) <= tol * np.maximum(1.0, np.abs(b)))


@pytest.mark.parametrize("name,params", PARAM_SETS, ids=[n for n, _ in PARAM_SETS])
def test_mass_bias_gravity_match_lagrange(name, params):
    rng = np.random.default_rng(_seed(name))
    for _ in range(N_STATES):
        s = sm.random_state(rng)
        A = model.mass_matrix(params, s[2], s[4])
        assert _close(A, sm.mass_matrix(params, s)), (s, A, sm.mass_matrix(params, s))
        assert _close(model.bias_vector(params, s), sm.bias_vector(params, s)), s
        assert _close(model.gravity_vector(params, s[2], s[4]), sm.gravity_vector(params, s)), s


@pytest.mark.parametrize("name,params", PARAM_SETS, ids=[n for n, _ in PARAM_SETS])
def test_forward_dynamics_matches_lagrange(name, params):
    rng = np.random.default_rng(_seed(name) + 7)
    for _ in range(N_STATES):
        s = sm.random_state(rng)
        u = rng.uniform(-30, 30), rng.uniform(-8, 8)
        got = model.forward_dynamics(params, s, u)
        want = sm.forward_dynamics(params, s, u)
        assert _close(got, want), (s, u, got, want)
        # and the state derivative is assembled in the state order (x, ẋ, θ1, θ̇1, θ2, θ̇2)
        assert _close(model.state_derivative(params, s, u), sm.state_derivative(params, s, u))


@pytest.mark.parametrize("name,params", PARAM_SETS, ids=[n for n, _ in PARAM_SETS])
def test_energies_match_symbolic(name, params):
    rng = np.random.default_rng(_seed(name) + 11)
    states = np.array([sm.random_state(rng) for _ in range(N_STATES)])
    e2 = model.link2_energy(params, states)
    et = model.total_energy(params, states)
    assert e2.shape == et.shape == (N_STATES,)
    for i, s in enumerate(states):
        assert _close(e2[i], sm.link2_energy(params, s)), s
        assert _close(et[i], sm.total_energy(params, s)), s
        assert _close(model.link2_energy(params, s), e2[i], 1e-15)  # single state → float
    assert isinstance(model.link2_energy(params, states[0]), float)


def test_link2_velocity_is_eq10():
    rng = np.random.default_rng(5)
    d = sm.derive()
    import sympy as sp

    f = sp.lambdify((sm.PARAMS, sm.STATE), d.v2, "numpy")
    for _ in range(50):
        s = sm.random_state(rng)
        want = np.array(f(sm._p(dipc.PAPER), tuple(s)), dtype=float).reshape(2)
        assert _close(model.link2_com_velocity(dipc.PAPER, s), want)


@pytest.mark.parametrize("name,params", PARAM_SETS[:3], ids=[n for n, _ in PARAM_SETS[:3]])
def test_joint_force_and_F_match_newton_euler(name, params):
    """(5), (6) corrected and (7) corrected against m2·(a_COM2 + g·ĵ) projected (Newton–Euler)."""
    rng = np.random.default_rng(_seed(name) + 13)
    for _ in range(N_STATES):
        s = sm.random_state(rng)
        u = rng.uniform(-20, 20), rng.uniform(-5, 5)
        acc = sm.forward_dynamics(params, s, u)
        fx, fy = model.joint_force_link2(params, s, acc)
        fx_ne, fy_ne = sm.joint_force_link2(params, s, acc)
        assert _close((fx, fy), (fx_ne, fy_ne)), s
        assert _close(model.interaction_force(params, s, accelerations=acc),
                      sm.interaction_force(params, s, acc))
        # giving u instead of the accelerations is the same thing
        assert _close(model.interaction_force(params, s, u=u), sm.interaction_force(params, s, acc))


def _impulse_momentum(params, th2, th1d_m, th2d_m):
    """θ̇2⁺ and ΔE2 from conservation of link 2's angular momentum about joint 2 (cart held).

    The impulse of the sudden stop acts at joint 2, so H_J2 = (I2 + m2·d2²)·ω + m2·d2·(r̂ × v_J2)
    is conserved (the v_J2 × m·v_G term is bounded and integrates to 0 over Δt → 0).
    Computed from the positions/velocities directly, without the paper's (17)–(19).
    """
    p = params
    th1 = 0.3  # H_J2 and KE2 do not depend on θ1 (rotation invariance); any value works
    e_r = np.array([math.cos(th1 + th2), math.sin(th1 + th2)])
    e_t = np.array([-math.sin(th1 + th2), math.cos(th1 + th2)])

    def h_and_ke(th1d, th2d):
        w = th1d + th2d
        v_j2 = p.l1 * th1d * np.array([-math.sin(th1), math.cos(th1)])
        v_g = v_j2 + p.d2 * w * e_t
        r = p.d2 * e_r
        h = p.I2 * w + p.m2 * (r[0] * v_g[1] - r[1] * v_g[0])
        ke = 0.5 * p.I2 * w * w + 0.5 * p.m2 * float(v_g @ v_g)
        return h, ke

    h_minus, ke_minus = h_and_ke(th1d_m, th2d_m)
    th2d_p = h_minus / (p.I2 + p.m2 * p.d2 ** 2)   # after: θ̇1 = 0, ω = θ̇2⁺, v_J2 = 0
    _, ke_plus = h_and_ke(0.0, th2d_p)
    return th2d_p, ke_plus - ke_minus


@pytest.mark.parametrize("name,params", PARAM_SETS[:3], ids=[n for n, _ in PARAM_SETS[:3]])
def test_velocity_jump_and_stop_loss_match_impulse_momentum(name, params):
    rng = np.random.default_rng(17)
    for _ in range(100):
        th2, a, b = rng.uniform(-math.pi, math.pi), rng.uniform(-5, 5), rng.uniform(-5, 5)
        jump, loss = _impulse_momentum(params, th2, a, b)
        assert math.isclose(model.velocity_jump(params, th2, a, b), jump, rel_tol=1e-12, abs_tol=1e-12)
        assert math.isclose(model.stop_loss(params, th2, a), loss, rel_tol=1e-11, abs_tol=1e-13)
        assert model.stop_loss(params, th2, a) <= 0.0


def test_upright_potential_is_E2T():
    """E2T (nomenclature) is E2 at (π/2, 0) at rest: from the symbolic energy."""
    for _, params in PARAM_SETS:
        up = [0.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0]
        assert math.isclose(params.E2T, sm.link2_energy(params, up), rel_tol=1e-13)
        assert math.isclose(model.E2T(params), params.E2T, rel_tol=0, abs_tol=0)
