"""Property tests (hypothesis): A(q) symmetric positive definite for any angles and any valid
parameters; forward then inverse dynamics return the inputs and θ̈2.

Truth: positive definiteness of a kinetic energy (Cholesky, and T = ½·q̇ᵀA q̇ > 0 computed from
the centre-of-mass velocities directly); the equations of motion themselves, checked row by row.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

import dipc
from dipc import model

angle = st.floats(-4 * math.pi, 4 * math.pi, allow_nan=False)
rate = st.floats(-20.0, 20.0, allow_nan=False)
mass = st.floats(1e-2, 1e2)
length = st.floats(1e-2, 10.0)
inertia = st.floats(0.0, 10.0)


@st.composite
def params(draw):
    return dipc.Params(m0=draw(mass), m1=draw(mass), m2=draw(mass), l1=draw(length),
                       l2=draw(length), d1=draw(length), d2=draw(length), I1=draw(inertia),
                       I2=draw(inertia), g=draw(st.floats(0.1, 30.0)))


def _kinetic_from_velocities(p, s):
    """T from the velocities of the centres of mass (no use of A)."""
    _, xd, th1, th1d, th2, th2d = s
    w = th1d + th2d
    v1 = np.array([xd - p.d1 * th1d * math.sin(th1), p.d1 * th1d * math.cos(th1)])
    v2 = np.array([xd - p.l1 * th1d * math.sin(th1) - p.d2 * w * math.sin(th1 + th2),
                   p.l1 * th1d * math.cos(th1) + p.d2 * w * math.cos(th1 + th2)])
    return (0.5 * p.m0 * xd ** 2 + 0.5 * p.m1 * v1 @ v1 + 0.5 * p.I1 * th1d ** 2
            + 0.5 * p.m2 * v2 @ v2 + 0.5 * p.I2 * w ** 2)


@given(params(), angle, angle, rate, rate, rate)
def test_mass_matrix_symmetric_positive_definite(p, th1, th2, xd, th1d, th2d):
    A = model.mass_matrix(p, th1, th2)
    assert A.shape == (3, 3)
    assert np.array_equal(A, A.T)
    np.linalg.cholesky(A)   # raises LinAlgError unless positive definite
    qd = np.array([xd, th1d, th2d])
    T = 0.5 * qd @ A @ qd
    T_direct = _kinetic_from_velocities(p, (0.0, xd, th1, th1d, th2, th2d))
    assert math.isclose(T, T_direct, rel_tol=1e-9, abs_tol=1e-12)


@given(params(), st.tuples(st.floats(-2, 2), rate, angle, rate, angle, rate),
       st.floats(-100, 100), st.floats(-30, 30))
def test_forward_then_inverse_dynamics_round_trip(p, s, u1, u2):
    acc = model.forward_dynamics(p, s, (u1, u2))
    v1, v2, th2dd = model.inverse_dynamics(p, s, acc[0], acc[1])
    # scale of the terms in the equations (so that cancellation does not fool the tolerance)
    A = model.mass_matrix(p, s[2], s[4])
    terms = np.abs(A) @ np.abs(acc) + np.abs(model.bias_vector(p, s)) \
        + np.abs(model.gravity_vector(p, s[2], s[4])) + abs(u1) + abs(u2)
    assert abs(v1 - u1) <= 1e-9 * max(1.0, terms[0])
    assert abs(v2 - u2) <= 1e-9 * max(1.0, terms[1])
    assert abs(th2dd - acc[2]) <= 1e-9 * max(1.0, terms[2] / A[2, 2])


@given(params(), st.tuples(st.floats(-2, 2), rate, angle, rate, angle, rate),
       st.floats(-50, 50), st.floats(-50, 50))
def test_inverse_dynamics_satisfies_all_three_rows(p, s, xdd, th1dd):
    """Inverse dynamics: the returned (u1, u2, θ̈2) satisfy A·q̈ + B + G = [u1, u2, 0]."""
    u1, u2, th2dd = model.inverse_dynamics(p, s, xdd, th1dd)
    qdd = np.array([xdd, th1dd, th2dd])
    A = model.mass_matrix(p, s[2], s[4])
    lhs = A @ qdd + model.bias_vector(p, s) + model.gravity_vector(p, s[2], s[4])
    scale = np.abs(A) @ np.abs(qdd) + np.abs(model.bias_vector(p, s)) \
        + np.abs(model.gravity_vector(p, s[2], s[4]))
    assert np.all(np.abs(lhs - [u1, u2, 0.0]) <= 1e-9 * np.maximum(1.0, scale))


@given(params(), angle, rate)
def test_stop_loss_never_gains_energy(p, th2, th1d):
    """(19): ΔE2 ≤ 0 (and = 0 for θ̇1⁻ = 0)."""
    loss = model.stop_loss(p, th2, th1d)
    assert loss <= 0.0
    if th1d == 0.0:
        assert loss == 0.0
