"""The catch when joint 2 sticks: the LQR of the locked plant (issue 21).

With Coulomb friction at the passive joint, link 2 near upright sticks to link 1 whenever the
joint torque that keeps it there is below the Coulomb level: the plant is then one rigid body
(link 1 with link 2 at a fixed relative angle) on the cart, with state (x, ẋ, θ1, θ̇1). The full
LQR on that plant is unstable (at the paper's parameters and the `realistic` weights, a pole at
+104 1/s: docs/real-data.md), so the balance runs into the rail. :func:`locked_design` is the
LQR of the locked plant, from the plant's own linearization (:func:`dipc.model.linearize`) and
mass matrix with the constraint θ̈2 = 0; the balance uses it while link 2 sticks near upright
(``SwingUpConfig.lock_angle``).
"""

from __future__ import annotations

import math

import numpy as np

from dipc.controllers.lqr import riccati_gain
from dipc.model import UPRIGHT, linearize, mass_matrix
from dipc.params import Params


def _upright_terms(params: Params):
    """(M, ∂G/∂θ1, ∂G/∂θ2) at the upright: the mass matrix (3)–(4) and the gravity's gradient,
    −M times the acceleration rows of the plant's linearization."""
    a_full, _ = linearize(params, UPRIGHT)
    m = mass_matrix(params, UPRIGHT[2], UPRIGHT[4])
    return m, -m @ a_full[[1, 3, 5], 2], -m @ a_full[[1, 3, 5], 4]


def locked_model(params: Params) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A 4×4, B 4×2, T 1×6) of the locked plant about the upright, state (x, ẋ, θ1, θ̇1).

    The full linearization's acceleration rows are M⁻¹·(B·u − ∂G/∂q·q); with θ2 held, the
    constraint torque at joint 2 takes the passive row, and the cart and link 1 rows are
    M_l·(ẍ, θ̈1) = u − ∂G_l/∂θ1·Δθ1 (M_l the upper 2×2 of M). ``T`` is the joint-2 torque
    the constraint needs as a linear function of (x, ẋ, θ1, θ̇1, u1, u2): −(a13·ẍ + a23·θ̈1 +
    ∂g3/∂θ1·Δθ1); the joint sticks while |T·(e, u)| is below its Coulomb level.
    """
    m, dg, _ = _upright_terms(params)
    a13, a23 = m[0, 2], m[1, 2]
    ml = m[:2, :2]
    acc_u = np.linalg.inv(ml)               # (ẍ, θ̈1) per unit u
    acc_th = -acc_u @ dg[:2]                # (ẍ, θ̈1) per unit Δθ1
    a = np.zeros((4, 4))
    a[0, 1] = a[2, 3] = 1.0
    a[[1, 3], 2] = acc_th
    b = np.zeros((4, 2))
    b[[1, 3], :] = acc_u
    t = np.zeros(6)
    t[2] = -(a13 * acc_th[0] + a23 * acc_th[1] + dg[2])
    t[4:] = -(a13 * acc_u[0] + a23 * acc_u[1])
    return a, b, t.reshape(1, 6)


def locked_design(params: Params, q, r, control_rate: float | None = 1000.0,
                  torque_ref: float = math.inf, cart: float = 1.0) -> np.ndarray:
    """The LQR gain (2×4) of the locked plant, u = −K·(x, ẋ, θ1 − π/2, θ̇1): the cart's and
    link 1's weights of the full design (``q[:4]``, the cart's two times ``cart``), ``r``, plus
    (τ2/``torque_ref``)² on the joint-2 torque the constraint needs (a cross-weighted LQR: the
    catch keeps the torque that holds link 2 below the joint's Coulomb level), discrete (ZOH)
    at ``control_rate`` or continuous for ``None``."""
    a, b, t = locked_model(params)
    w = 1.0 / torque_ref**2
    te, tu = t[:, :4], t[:, 4:]
    qv = np.asarray(q, dtype=float)[:4] * (cart, cart, 1.0, 1.0)
    qm = np.diag(qv) + w * te.T @ te
    rm = np.diag(np.asarray(r, dtype=float)) + w * tu.T @ tu
    return riccati_gain(a, b, qm, rm, control_rate, n=w * te.T @ tu)[0]


def lock_shift(params: Params) -> float:
    """dθ1/dθ2 of the locked plant's upright: link 1 at π/2 + shift·θ2 puts the centre of mass
    of both links over joint 1 (∂g2/∂θ1·Δθ1 + ∂g2/∂θ2·θ2 = 0)."""
    _, dg1, dg2 = _upright_terms(params)
    return float(-dg2[1] / dg1[1])


__all__ = ["lock_shift", "locked_design", "locked_model"]
