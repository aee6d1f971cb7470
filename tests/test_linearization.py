"""model.linearize against central finite differences, and equilibria from the symbolic model.

Truth: a central-difference Jacobian of the (symbolic, numpy-solved) state derivative; the
symbolic G(q) for the input that holds a configuration at rest.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import _sympy_model as sm
import dipc
from dipc import model

P = dipc.PAPER


def _fd_jacobians(params, s, u, h=1e-6):
    s = np.asarray(s, dtype=float)
    u = np.asarray(u, dtype=float)
    ja = np.zeros((6, 6))
    jb = np.zeros((6, 2))
    for j in range(6):
        e = np.zeros(6)
        e[j] = h
        ja[:, j] = (sm.state_derivative(params, s + e, u) - sm.state_derivative(params, s - e, u)) / (2 * h)
    for j in range(2):
        e = np.zeros(2)
        e[j] = h
        jb[:, j] = (sm.state_derivative(params, s, u + e) - sm.state_derivative(params, s, u - e)) / (2 * h)
    return ja, jb


def _equilibria():
    up = np.array([0.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0])
    a = np.array([0.3, 0.0, 1.0, 0.0, math.pi / 2 - 1.0, 0.0])           # link 2 up, link 1 tilted
    b = np.array([-0.2, 0.0, 2.0, 0.0, -math.pi / 2 - 2.0, 0.0])         # link 2 hanging down
    c = np.array([0.0, 0.0, -math.pi / 2, 0.0, math.pi, 0.0])            # link 1 down, link 2 up
    return [("upright", up), ("tilted_link2_up", a), ("tilted_link2_down", b), ("down_up", c)]


EQUILIBRIA = _equilibria()


@pytest.mark.parametrize("name,s", EQUILIBRIA, ids=[n for n, _ in EQUILIBRIA])
@pytest.mark.parametrize("params", [P, P.replace(m2=0.3, d2=0.15, I1=0.0)], ids=["paper", "variant"])
def test_linearize_matches_finite_differences(name, s, params):
    u = model.equilibrium_input(params, s)
    # the equilibrium input is the symbolic G(q): U = G at rest (B = 0)
    G = sm.gravity_vector(params, s)
    assert np.allclose(u, G[:2], rtol=1e-12, atol=1e-12) and abs(G[2]) < 1e-12
    # it holds the state at rest: zero derivative (symbolic model)
    assert np.allclose(sm.state_derivative(params, s, u), 0.0, atol=1e-12)
    a_lin, b_lin = model.linearize(params, s)
    a_fd, b_fd = _fd_jacobians(params, s, u)
    assert a_lin.shape == (6, 6) and b_lin.shape == (6, 2)
    assert np.allclose(a_lin, a_fd, rtol=1e-6, atol=1e-6), np.max(np.abs(a_lin - a_fd))
    assert np.allclose(b_lin, b_fd, rtol=1e-6, atol=1e-6), np.max(np.abs(b_lin - b_fd))
    # passing the same input explicitly is accepted and gives the same result
    a2, b2 = model.linearize(params, s, u)
    assert np.array_equal(a2, a_lin) and np.array_equal(b2, b_lin)


def test_upright_is_an_equilibrium_and_default():
    assert np.array_equal(model.UPRIGHT, [0.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0])
    assert np.allclose(model.state_derivative(P, model.UPRIGHT), 0.0, atol=1e-13)
    assert np.allclose(model.equilibrium_input(P, model.UPRIGHT), 0.0, atol=1e-13)
    a0, b0 = model.linearize(P)
    a1, b1 = model.linearize(P, model.UPRIGHT)
    assert np.array_equal(a0, a1) and np.array_equal(b0, b1)
    # upright of the DIPC is open-loop unstable (a positive real eigenvalue) but controllable
    assert np.max(np.linalg.eigvals(a0).real) > 1.0
    ctrb = np.hstack([np.linalg.matrix_power(a0, k) @ b0 for k in range(6)])
    assert np.linalg.matrix_rank(ctrb) == 6


@pytest.mark.parametrize("state", [
    [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],                   # link 2 not vertical: g3 ≠ 0
    [0.0, 0.0, 1.45, 0.0, -2.0 * math.pi / 3, 0.0],   # the paper's start (34)
    [0.0, 0.1, math.pi / 2, 0.0, 0.0, 0.0],           # moving cart
    [0.0, 0.0, math.pi / 2, 0.0, 0.0, -0.2],          # moving link 2
])
def test_non_equilibrium_is_refused(state):
    with pytest.raises(dipc.DipcError):
        model.linearize(P, state)
    with pytest.raises(dipc.DipcError):
        model.equilibrium_input(P, state)


def test_wrong_input_for_the_equilibrium_is_refused():
    with pytest.raises(dipc.DipcError, match="u"):
        model.linearize(P, model.UPRIGHT, (1.0, 0.0))
