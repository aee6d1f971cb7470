"""Viscous cart friction b0 (not in the paper; default 0) against a power balance and a
finite-difference Jacobian, and the swing-up with a plant that has friction."""

from __future__ import annotations

import math

import numpy as np
import pytest

import dipc
from dipc import metrics, model
from dipc.control import ConstantInput

P = dipc.PAPER


def test_default_is_frictionless_and_friction_only_touches_the_cart_row():
    assert P.b0 == 0.0
    rng = np.random.default_rng(0)
    pf = P.replace(b0=2.5)
    for s in rng.uniform(-2, 2, (50, 6)):
        u = rng.uniform(-5, 5, 2)
        a0 = model.forward_dynamics(P, s, u)
        af = model.forward_dynamics(pf, s, u)
        # friction acts like an extra cart force −b0·ẋ
        assert np.allclose(af, model.forward_dynamics(P, s, (u[0] - 2.5 * s[1], u[1])), atol=1e-12)
        if s[1] == 0:
            assert np.array_equal(a0, af)
        # inverse dynamics supplies the force that overcomes it
        u1, u2, t2dd = model.inverse_dynamics(pf, s, af[0], af[1])
        assert (u1, u2, t2dd) == pytest.approx((u[0], u[1], af[2]), abs=1e-9)


def test_friction_dissipates_exactly_b0_xdot_squared():
    """Power balance: dE/dt = u1·ẋ + u2·θ̇1 − b0·ẋ², so a passive run loses ∫ b0·ẋ² dt."""
    pf = P.replace(b0=1.5)
    s0 = (0.0, 0.8, 1.2, 1.0, -2.0, 3.0)
    cfg = dipc.SimConfig(control_rate=2000.0, substeps=4)
    tr = dipc.simulate(pf, ConstantInput(0.0, 0.0), s0, 2.0, cfg)
    E = model.total_energy(pf, tr.states)
    xd = tr.states[:, 1]
    dt = tr.t[1] - tr.t[0]
    # Simpson's rule on the fine record (odd number of samples)
    w = np.ones(len(xd))
    w[1:-1:2], w[2:-1:2] = 4.0, 2.0
    lost = 1.5 * np.sum(w * xd**2) * dt / 3.0
    assert E[0] - E[-1] == pytest.approx(lost, rel=1e-6)
    assert np.all(np.diff(E) <= 1e-12)  # never gains energy


def test_linearization_with_friction_matches_finite_differences():
    pf = P.replace(b0=3.0)
    a, b = model.linearize(pf)
    h = 1e-6
    u0 = model.equilibrium_input(pf, model.UPRIGHT)
    jac = np.zeros((6, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = h
        jac[:, j] = (model.state_derivative(pf, model.UPRIGHT + e, u0)
                     - model.state_derivative(pf, model.UPRIGHT - e, u0)) / (2 * h)
    assert np.allclose(a, jac, atol=1e-6)
    assert a[1, 1] < 0  # the cart's velocity decays by itself


@pytest.mark.parametrize("known", [False, True])
def test_swing_up_with_cart_friction(known):
    """b0 = 1 N·s/m in the plant: balanced whether or not the controller's model includes it."""
    plant = P.replace(b0=1.0)
    model_params = plant if known else P
    c = dipc.SwingUpController(model_params)
    tr = dipc.simulate(model_params, c, dipc.PAPER_START, 8.0, plant=plant)
    m = metrics.summary(tr, model_params)
    assert m["success"], m
    if known:
        assert m["max_abs_x_before_balance"] < 1e-3  # compensated: the cart is still held


def test_negative_friction_is_refused():
    with pytest.raises(dipc.ParameterError, match="b0"):
        P.replace(b0=-0.1)
    with pytest.raises(dipc.ParameterError, match="b0"):
        P.replace(b0=math.nan)
