"""The model's scalar core: every equation of the plant, written once.

This module is the model layer's engine room (``dipc.model`` is its public, array-friendly face).
Each function takes the parameter array ``p`` (see :data:`dipc.params.PARAM_FIELDS`) and plain
floats, returns floats or tuples of floats, and allocates nothing, so that numba compiles it into
the closed loop and the very same source runs as plain Python when the JIT is off.

Conventions (ERRATA preamble): gravity along −Y; θ1 counter-clockwise from +X (upright π/2);
θ2 relative to link 1 (upright 0); joint 2 at (x + l1·C1, l1·S1); U = [u1, u2, 0].
"""

from __future__ import annotations

import math

from ._jit import njit

# indices into the parameter array (PARAM_FIELDS order)
M0, M1, M2, L1, L2, D1, D2, I1, I2, G = range(10)


@njit
def mass_entries(p, th1, th2):
    """Entries (a11, a12, a13, a22, a23, a33) of the symmetric inertia matrix A(q), eq. (3)–(4)."""
    s1 = math.sin(th1)
    s12 = math.sin(th1 + th2)
    c2 = math.cos(th2)
    m1, m2, l1, d1, d2 = p[M1], p[M2], p[L1], p[D1], p[D2]
    a11 = p[M0] + m1 + m2
    a12 = -(m1 * d1 * s1 + m2 * l1 * s1 + m2 * d2 * s12)
    a13 = -m2 * d2 * s12
    a33 = p[I2] + m2 * d2 * d2
    a23 = a33 + m2 * l1 * d2 * c2
    a22 = p[I1] + m1 * d1 * d1 + a33 + m2 * l1 * l1 + 2.0 * m2 * l1 * d2 * c2
    return a11, a12, a13, a22, a23, a33


@njit
def bias_entries(p, th1, th2, th1d, th2d):
    """Velocity terms (b1, b2, b3) of B(q, q̇), eq. (4) with b1 corrected (ERRATA 1).

    b1 = −(m1·d1 + m2·l1)·C1·θ̇1² − m2·d2·C12·(θ̇1 + θ̇2)²; the printed b1 has θ̇2² in place of
    (θ̇1 + θ̇2)², dropping −2·m2·d2·C12·θ̇1·θ̇2.
    """
    m2, l1, d2 = p[M2], p[L1], p[D2]
    w = th1d + th2d
    c1 = math.cos(th1)
    c12 = math.cos(th1 + th2)
    s2 = math.sin(th2)
    b1 = -(p[M1] * p[D1] + m2 * l1) * c1 * th1d * th1d - m2 * d2 * c12 * w * w
    b2 = -m2 * l1 * d2 * s2 * (2.0 * th1d + th2d) * th2d
    b3 = m2 * l1 * d2 * s2 * th1d * th1d
    return b1, b2, b3


@njit
def gravity_entries(p, th1, th2):
    """Gravity terms (g2, g3) of G(q) = [0, g2, g3], eq. (4)."""
    m2, g = p[M2], p[G]
    c1 = math.cos(th1)
    c12 = math.cos(th1 + th2)
    g2 = p[M1] * g * p[D1] * c1 + m2 * g * (p[L1] * c1 + p[D2] * c12)
    g3 = m2 * g * p[D2] * c12
    return g2, g3


@njit
def solve_mass(a11, a12, a13, a22, a23, a33, r1, r2, r3):
    """Solve A·z = r by A⁻¹ = adj(A)/det(A), eq. (25)–(26) with the cofactors of ERRATA 5."""
    c11 = a22 * a33 - a23 * a23
    c12 = -(a12 * a33 - a13 * a23)
    c13 = a12 * a23 - a13 * a22
    c22 = a11 * a33 - a13 * a13
    c23 = -(a11 * a23 - a12 * a13)
    c33 = a11 * a22 - a12 * a12
    det = a11 * c11 + a12 * c12 + a13 * c13
    z1 = (c11 * r1 + c12 * r2 + c13 * r3) / det
    z2 = (c12 * r1 + c22 * r2 + c23 * r3) / det
    z3 = (c13 * r1 + c23 * r2 + c33 * r3) / det
    return z1, z2, z3


@njit
def accelerations(p, x, xd, th1, th1d, th2, th2d, u1, u2):
    """Forward dynamics q̈ = A⁻¹(U − B − G), eq. (1) and (24): returns (ẍ, θ̈1, θ̈2)."""
    a11, a12, a13, a22, a23, a33 = mass_entries(p, th1, th2)
    b1, b2, b3 = bias_entries(p, th1, th2, th1d, th2d)
    g2, g3 = gravity_entries(p, th1, th2)
    return solve_mass(a11, a12, a13, a22, a23, a33, u1 - b1, u2 - b2 - g2, -b3 - g3)


@njit
def passive_acceleration(p, x, xd, th1, th1d, th2, th2d, xdd, th1dd):
    """θ̈2 from the passive (third) row of (1) given ẍ and θ̈1; a33 = I2 + m2·d2² > 0 always."""
    _, _, a13, _, a23, a33 = mass_entries(p, th1, th2)
    b3 = p[M2] * p[L1] * p[D2] * math.sin(th2) * th1d * th1d
    g3 = p[M2] * p[G] * p[D2] * math.cos(th1 + th2)
    return -(a13 * xdd + a23 * th1dd + b3 + g3) / a33


@njit
def actuated_inputs(p, x, xd, th1, th1d, th2, th2d, xdd, th1dd):
    """Inverse dynamics of the actuated pair: given (ẍ, θ̈1) return (u1, u2, θ̈2).

    θ̈2 follows from the passive row; u1 and u2 are the first two rows of (1).
    """
    a11, a12, a13, a22, a23, a33 = mass_entries(p, th1, th2)
    b1, b2, b3 = bias_entries(p, th1, th2, th1d, th2d)
    g2, g3 = gravity_entries(p, th1, th2)
    th2dd = -(a13 * xdd + a23 * th1dd + b3 + g3) / a33
    u1 = a11 * xdd + a12 * th1dd + a13 * th2dd + b1
    u2 = a12 * xdd + a22 * th1dd + a23 * th2dd + b2 + g2
    return u1, u2, th2dd


@njit
def link2_com_velocity(p, x, xd, th1, th1d, th2, th2d):
    """Velocity (v2X, v2Y) of the centre of mass of link 2, eq. (10)."""
    w = th1d + th2d
    l1, d2 = p[L1], p[D2]
    vx = xd - l1 * th1d * math.sin(th1) - w * d2 * math.sin(th1 + th2)
    vy = l1 * th1d * math.cos(th1) + w * d2 * math.cos(th1 + th2)
    return vx, vy


@njit
def link2_energy(p, x, xd, th1, th1d, th2, th2d):
    """Total energy E2 of link 2, eq. (9) [J]; zero potential at the height of the rail."""
    w = th1d + th2d
    vx, vy = link2_com_velocity(p, x, xd, th1, th1d, th2, th2d)
    m2 = p[M2]
    pot = m2 * p[G] * (p[L1] * math.sin(th1) + p[D2] * math.sin(th1 + th2))
    return 0.5 * p[I2] * w * w + 0.5 * m2 * (vx * vx + vy * vy) + pot


@njit
def total_energy(p, x, xd, th1, th1d, th2, th2d):
    """Total mechanical energy of cart, link 1 and link 2 [J] (kinetic + potential)."""
    m1, d1 = p[M1], p[D1]
    v1x = xd - d1 * th1d * math.sin(th1)
    v1y = d1 * th1d * math.cos(th1)
    cart = 0.5 * p[M0] * xd * xd
    link1 = 0.5 * m1 * (v1x * v1x + v1y * v1y) + 0.5 * p[I1] * th1d * th1d
    link1 += m1 * p[G] * d1 * math.sin(th1)
    return cart + link1 + link2_energy(p, x, xd, th1, th1d, th2, th2d)


@njit
def interaction_force(p, x, xd, th1, th1d, th2, th2d, xdd, th1dd, th2dd):
    """Force F on link 2 at joint 2 along the motion of joint 2, eq. (7) corrected (ERRATA 3).

    F = m2·[−ẍ·S1 + l1·θ̈1 + g·C1 + d2·(θ̈1 + θ̈2)·C2 − d2·(θ̇1 + θ̇2)²·S2]; the printed (7) has
    velocities (θ̇1 + θ̇2) where the accelerations (θ̈1 + θ̈2) belong.
    """
    w = th1d + th2d
    return p[M2] * (-xdd * math.sin(th1) + p[L1] * th1dd + p[G] * math.cos(th1)
                    + p[D2] * (th1dd + th2dd) * math.cos(th2) - p[D2] * w * w * math.sin(th2))


@njit
def joint_force_link2(p, x, xd, th1, th1d, th2, th2d, xdd, th1dd, th2dd):
    """(F_x, F_y) on link 2 at joint 2 in the frame of link 2, eq. (5) and (6) (ERRATA 2)."""
    w = th1d + th2d
    m2, l1, d2, g = p[M2], p[L1], p[D2], p[G]
    s2, c2 = math.sin(th2), math.cos(th2)
    s12, c12 = math.sin(th1 + th2), math.cos(th1 + th2)
    fx = m2 * (xdd * c12 - d2 * w * w + l1 * (th1dd * s2 - th1d * th1d * c2) + g * s12)
    fy = m2 * (-xdd * s12 + d2 * (th1dd + th2dd) + l1 * (th1dd * c2 + th1d * th1d * s2)
               + g * c12)
    return fx, fy


@njit
def stop_loss(p, th2, th1d_minus):
    """ΔE2 of a sudden stop of link 1 with the cart held, eq. (19) [J]; always ≤ 0."""
    m2, l1, d2 = p[M2], p[L1], p[D2]
    j2 = p[I2] + m2 * d2 * d2
    c2 = math.cos(th2)
    return 0.5 * m2 * l1 * l1 * (m2 * d2 * d2 * c2 * c2 / j2 - 1.0) * th1d_minus * th1d_minus


@njit
def velocity_jump(p, th2, th1d_minus, th2d_minus):
    """θ̇2⁺ after a sudden stop of link 1 with the cart held, eq. (17)."""
    m2, d2 = p[M2], p[D2]
    j2 = p[I2] + m2 * d2 * d2
    return th2d_minus + (1.0 + m2 * p[L1] * d2 * math.cos(th2) / j2) * th1d_minus


@njit
def rk4_step(p, x, xd, th1, th1d, th2, th2d, u1, u2, h):
    """One classical Runge–Kutta step of length h with the inputs held: returns the new state."""
    a1, b1, c1 = accelerations(p, x, xd, th1, th1d, th2, th2d, u1, u2)
    hh = 0.5 * h
    x2, xd2 = x + hh * xd, xd + hh * a1
    t12, t1d2 = th1 + hh * th1d, th1d + hh * b1
    t22, t2d2 = th2 + hh * th2d, th2d + hh * c1
    a2, b2, c2 = accelerations(p, x2, xd2, t12, t1d2, t22, t2d2, u1, u2)
    x3, xd3 = x + hh * xd2, xd + hh * a2
    t13, t1d3 = th1 + hh * t1d2, th1d + hh * b2
    t23, t2d3 = th2 + hh * t2d2, th2d + hh * c2
    a3, b3, c3 = accelerations(p, x3, xd3, t13, t1d3, t23, t2d3, u1, u2)
    x4, xd4 = x + h * xd3, xd + h * a3
    t14, t1d4 = th1 + h * t1d3, th1d + h * b3
    t24, t2d4 = th2 + h * t2d3, th2d + h * c3
    a4, b4, c4 = accelerations(p, x4, xd4, t14, t1d4, t24, t2d4, u1, u2)
    s = h / 6.0
    return (x + s * (xd + 2.0 * xd2 + 2.0 * xd3 + xd4),
            xd + s * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
            th1 + s * (th1d + 2.0 * t1d2 + 2.0 * t1d3 + t1d4),
            th1d + s * (b1 + 2.0 * b2 + 2.0 * b3 + b4),
            th2 + s * (th2d + 2.0 * t2d2 + 2.0 * t2d3 + t2d4),
            th2d + s * (c1 + 2.0 * c2 + 2.0 * c3 + c4))


@njit
def wrap_angle(a):
    """Wrap an angle to (−π, π]."""
    two_pi = 2.0 * math.pi
    w = a - two_pi * math.floor((a + math.pi) / two_pi)
    if w <= -math.pi:
        w = math.pi
    return w
