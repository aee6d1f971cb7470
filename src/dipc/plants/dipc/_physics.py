"""The model's scalar core: every equation of the plant, written once.

This module is the model layer's engine room (``dipc.model`` is its public, array-friendly face).
Each function takes the parameter array ``p`` (see :data:`dipc.params.PARAM_FIELDS`) and plain
floats, returns floats or tuples of floats, and allocates nothing, so that numba compiles it into
the closed loop and the very same source runs as plain Python when the JIT is off.

Conventions (ERRATA preamble): gravity along −Y; θ1 counter-clockwise from +X (upright π/2);
θ2 relative to link 1 (upright 0); joint 2 at (x + l1·C1, l1·S1); U = [u1, u2, 0].

Speed: the equations are written once, on the trigonometric values of the configuration
(the ``*_trig`` functions take ``tr = (S1, C1, S2, C2, S12, C12)``); the functions of angles
(:func:`mass_entries`, :func:`accelerations`, …) compute those six values once with
:func:`trig` and call them. :func:`trig` takes ``S12``/``C12`` from the angle-sum identities and
the rest from :func:`dipc._util.scalar.sincos` (branch-light, within about an ulp of libm).
"""

from __future__ import annotations

from ..._util.jit import njit

# FAST, INLINE, friction, V_STICK, wrap_angle: importable from here too, as before
from ..._util.scalar import FAST, INLINE, V_STICK, friction, sincos, wrap_angle  # noqa: F401
from ..._util.scalar import sincos_small as _sincos_small

# the parameter array as a tuple of floats (the generated DIPC's): what the closed loops pass to
# the kernels (a tuple lives in registers and needs no reference counting in the inner loops)
from ..generated.dipc import param_tuple  # noqa: F401

# indices into the parameter array (PARAM_FIELDS order)
M0, M1, M2, L1, L2, D1, D2, I1, I2, G, B0 = range(11)

# ---- sine and cosine: dipc._util.scalar; the shifted angles of an RK4 stage --------------
#: largest RK4 stage shift |δ| of an angle for which :func:`trig_shifted` uses the angle sums
SHIFT_MAX = 0.05


@njit(**FAST)
def trig(th1, th2):
    """tr = (S1, C1, S2, C2, S12, C12) of (θ1, θ2), with S12 = sin(θ1 + θ2), C12 = cos(θ1 + θ2).

    A call, not inlined by numba: LLVM inlines it into each caller all the same, while numba's
    IR inlining copied, typed and lowered its body at every one of its sites (2 of the first
    call's compile seconds, docs/decisions.md)."""
    s1, c1 = sincos(th1)
    s2, c2 = sincos(th2)
    return s1, c1, s2, c2, s1 * c2 + c1 * s2, c1 * c2 - s1 * s2


@njit(**INLINE)
def trig_shifted(tr, th1, th2, d1, d2):
    """trig(th1, th2) for th1 = θ1 + d1, th2 = θ2 + d2, given tr = trig(θ1, θ2).

    For the stages of an RK4 step the shifts are small: the angle sums with the sine and cosine
    of the shifts (short Taylor series) are cheaper than a new reduction and agree with
    :func:`trig` of the shifted angles to about an ulp; larger shifts use :func:`trig`.
    """
    if abs(d1) <= SHIFT_MAX and abs(d2) <= SHIFT_MAX:
        sa, ca = _sincos_small(d1)
        sb, cb = _sincos_small(d2)
        s1 = tr[0] * ca + tr[1] * sa
        c1 = tr[1] * ca - tr[0] * sa
        s2 = tr[2] * cb + tr[3] * sb
        c2 = tr[3] * cb - tr[2] * sb
        return s1, c1, s2, c2, s1 * c2 + c1 * s2, c1 * c2 - s1 * s2
    return trig(th1, th2)


# ---- the equations, on trigonometric values ----------------------------------------------------

@njit(**FAST)
def mass_entries_trig(p, tr):
    """Entries (a11, a12, a13, a22, a23, a33) of A(q), eq. (3)–(4), from tr = trig(θ1, θ2)."""
    s1, _, _, c2, s12, _ = tr
    m1, m2, l1, d1, d2 = p[M1], p[M2], p[L1], p[D1], p[D2]
    a11 = p[M0] + m1 + m2
    a12 = -(m1 * d1 * s1 + m2 * l1 * s1 + m2 * d2 * s12)
    a13 = -m2 * d2 * s12
    a33 = p[I2] + m2 * d2 * d2
    a23 = a33 + m2 * l1 * d2 * c2
    a22 = p[I1] + m1 * d1 * d1 + a33 + m2 * l1 * l1 + 2.0 * m2 * l1 * d2 * c2
    return a11, a12, a13, a22, a23, a33


@njit(**FAST)
def bias_entries_trig(p, tr, th1d, th2d):
    """Velocity terms (b1, b2, b3) of B(q, q̇), eq. (4) with b1 corrected (ERRATA 1).

    b1 = −(m1·d1 + m2·l1)·C1·θ̇1² − m2·d2·C12·(θ̇1 + θ̇2)²; the printed b1 has θ̇2² in place of
    (θ̇1 + θ̇2)², dropping −2·m2·d2·C12·θ̇1·θ̇2.
    """
    _, c1, s2, _, _, c12 = tr
    m2, l1, d2 = p[M2], p[L1], p[D2]
    w = th1d + th2d
    b1 = -(p[M1] * p[D1] + m2 * l1) * c1 * th1d * th1d - m2 * d2 * c12 * w * w
    b2 = -m2 * l1 * d2 * s2 * (2.0 * th1d + th2d) * th2d
    b3 = m2 * l1 * d2 * s2 * th1d * th1d
    return b1, b2, b3


@njit(**FAST)
def gravity_entries_trig(p, tr):
    """Gravity terms (g2, g3) of G(q) = [0, g2, g3], eq. (4)."""
    _, c1, _, _, _, c12 = tr
    m2, g = p[M2], p[G]
    g2 = p[M1] * g * p[D1] * c1 + m2 * g * (p[L1] * c1 + p[D2] * c12)
    g3 = m2 * g * p[D2] * c12
    return g2, g3


@njit(**FAST)
def solve_mass(a11, a12, a13, a22, a23, a33, r1, r2, r3):
    """Solve A·z = r by A⁻¹ = adj(A)/det(A), eq. (25)–(26) with the cofactors of ERRATA 5."""
    c11 = a22 * a33 - a23 * a23
    c12 = -(a12 * a33 - a13 * a23)
    c13 = a12 * a23 - a13 * a22
    c22 = a11 * a33 - a13 * a13
    c23 = -(a11 * a23 - a12 * a13)
    c33 = a11 * a22 - a12 * a12
    inv_det = 1.0 / (a11 * c11 + a12 * c12 + a13 * c13)
    z1 = (c11 * r1 + c12 * r2 + c13 * r3) * inv_det
    z2 = (c12 * r1 + c22 * r2 + c23 * r3) * inv_det
    z3 = (c13 * r1 + c23 * r2 + c33 * r3) * inv_det
    return z1, z2, z3


@njit(**INLINE)
def accelerations_trig(p, tr, th1d, th2d, u1, u2):
    """Forward dynamics q̈ = A⁻¹(U − B − G), eq. (1) and (24), from tr = trig(θ1, θ2)."""
    a11, a12, a13, a22, a23, a33 = mass_entries_trig(p, tr)
    b1, b2, b3 = bias_entries_trig(p, tr, th1d, th2d)
    g2, g3 = gravity_entries_trig(p, tr)
    return solve_mass(a11, a12, a13, a22, a23, a33, u1 - b1, u2 - b2 - g2, -b3 - g3)


@njit(**FAST)
def actuated_inputs_trig(p, tr, th1d, th2d, xdd, th1dd):
    """Inverse dynamics of the actuated pair from tr: (u1, u2, θ̈2) for given (ẍ, θ̈1).

    θ̈2 follows from the passive (third) row of (1), a33 = I2 + m2·d2² > 0 always; u1 and u2 are
    the first two rows of (1).
    """
    a11, a12, a13, a22, a23, a33 = mass_entries_trig(p, tr)
    b1, b2, b3 = bias_entries_trig(p, tr, th1d, th2d)
    g2, g3 = gravity_entries_trig(p, tr)
    th2dd = -(a13 * xdd + a23 * th1dd + b3 + g3) / a33
    u1 = a11 * xdd + a12 * th1dd + a13 * th2dd + b1
    u2 = a12 * xdd + a22 * th1dd + a23 * th2dd + b2 + g2
    return u1, u2, th2dd


@njit(**FAST)
def link2_com_velocity_trig(p, tr, xd, th1d, th2d):
    """Velocity (v2X, v2Y) of the centre of mass of link 2, eq. (10)."""
    s1, c1, _, _, s12, c12 = tr
    w = th1d + th2d
    l1, d2 = p[L1], p[D2]
    vx = xd - l1 * th1d * s1 - w * d2 * s12
    vy = l1 * th1d * c1 + w * d2 * c12
    return vx, vy


@njit(**FAST)
def link2_energy_trig(p, tr, xd, th1d, th2d):
    """Total energy E2 of link 2, eq. (9) [J]; zero potential at the height of the rail."""
    s1, _, _, _, s12, _ = tr
    w = th1d + th2d
    vx, vy = link2_com_velocity_trig(p, tr, xd, th1d, th2d)
    m2 = p[M2]
    pot = m2 * p[G] * (p[L1] * s1 + p[D2] * s12)
    return 0.5 * p[I2] * w * w + 0.5 * m2 * (vx * vx + vy * vy) + pot


@njit(**FAST)
def stop_loss_trig(p, c2, th1d_minus):
    """ΔE2 of a sudden stop of link 1 with the cart held, eq. (19) [J]; always ≤ 0."""
    m2, l1, d2 = p[M2], p[L1], p[D2]
    j2 = p[I2] + m2 * d2 * d2
    return 0.5 * m2 * l1 * l1 * (m2 * d2 * d2 * c2 * c2 / j2 - 1.0) * th1d_minus * th1d_minus


# ---- the same equations, on angles --------------------------------------------------------------

@njit(**FAST)
def mass_entries(p, th1, th2):
    """Entries (a11, a12, a13, a22, a23, a33) of the symmetric inertia matrix A(q), eq. (3)–(4)."""
    return mass_entries_trig(p, trig(th1, th2))


@njit(**FAST)
def bias_entries(p, th1, th2, th1d, th2d):
    """Velocity terms (b1, b2, b3) of B(q, q̇), eq. (4) with b1 corrected (ERRATA 1)."""
    return bias_entries_trig(p, trig(th1, th2), th1d, th2d)


@njit(**FAST)
def gravity_entries(p, th1, th2):
    """Gravity terms (g2, g3) of G(q) = [0, g2, g3], eq. (4)."""
    return gravity_entries_trig(p, trig(th1, th2))


@njit(**FAST)
def accelerations(p, x, xd, th1, th1d, th2, th2d, u1, u2):
    """Forward dynamics q̈ = A⁻¹(U − B − G), eq. (1) and (24): returns (ẍ, θ̈1, θ̈2).

    The cart's viscous friction −b0·ẋ (b0 = 0 in the paper) joins u1 in the first row.
    """
    return accelerations_trig(p, trig(th1, th2), th1d, th2d, u1 - p[B0] * xd, u2)


@njit(**FAST)
def actuated_inputs(p, x, xd, th1, th1d, th2, th2d, xdd, th1dd):
    """Inverse dynamics of the actuated pair: given (ẍ, θ̈1) return (u1, u2, θ̈2).

    θ̈2 follows from the passive row; u1 and u2 are the first two rows of (1) (u1 also
    overcomes the cart's friction b0·ẋ).
    """
    u1, u2, th2dd = actuated_inputs_trig(p, trig(th1, th2), th1d, th2d, xdd, th1dd)
    return u1 + p[B0] * xd, u2, th2dd


@njit(**FAST)
def link2_com_velocity(p, x, xd, th1, th1d, th2, th2d):
    """Velocity (v2X, v2Y) of the centre of mass of link 2, eq. (10)."""
    return link2_com_velocity_trig(p, trig(th1, th2), xd, th1d, th2d)


@njit(**FAST)
def link2_energy(p, x, xd, th1, th1d, th2, th2d):
    """Total energy E2 of link 2, eq. (9) [J]; zero potential at the height of the rail."""
    return link2_energy_trig(p, trig(th1, th2), xd, th1d, th2d)


@njit(**FAST)
def total_energy(p, x, xd, th1, th1d, th2, th2d):
    """Total mechanical energy of cart, link 1 and link 2 [J] (kinetic + potential)."""
    tr = trig(th1, th2)
    s1, c1 = tr[0], tr[1]
    m1, d1 = p[M1], p[D1]
    v1x = xd - d1 * th1d * s1
    v1y = d1 * th1d * c1
    cart = 0.5 * p[M0] * xd * xd
    link1 = 0.5 * m1 * (v1x * v1x + v1y * v1y) + 0.5 * p[I1] * th1d * th1d
    link1 += m1 * p[G] * d1 * s1
    return cart + link1 + link2_energy_trig(p, tr, xd, th1d, th2d)


@njit(**FAST)
def interaction_force(p, x, xd, th1, th1d, th2, th2d, xdd, th1dd, th2dd):
    """Force F on link 2 at joint 2 along the motion of joint 2, eq. (7) corrected (ERRATA 3).

    F = m2·[−ẍ·S1 + l1·θ̈1 + g·C1 + d2·(θ̈1 + θ̈2)·C2 − d2·(θ̇1 + θ̇2)²·S2]; the printed (7) has
    velocities (θ̇1 + θ̇2) where the accelerations (θ̈1 + θ̈2) belong.
    """
    s1, c1, s2, c2, _, _ = trig(th1, th2)
    w = th1d + th2d
    return p[M2] * (-xdd * s1 + p[L1] * th1dd + p[G] * c1
                    + p[D2] * (th1dd + th2dd) * c2 - p[D2] * w * w * s2)


@njit(**FAST)
def joint_force_link2(p, x, xd, th1, th1d, th2, th2d, xdd, th1dd, th2dd):
    """(F_x, F_y) on link 2 at joint 2 in the frame of link 2, eq. (5) and (6) (ERRATA 2)."""
    w = th1d + th2d
    m2, l1, d2, g = p[M2], p[L1], p[D2], p[G]
    _, _, s2, c2, s12, c12 = trig(th1, th2)
    fx = m2 * (xdd * c12 - d2 * w * w + l1 * (th1dd * s2 - th1d * th1d * c2) + g * s12)
    fy = m2 * (-xdd * s12 + d2 * (th1dd + th2dd) + l1 * (th1dd * c2 + th1d * th1d * s2)
               + g * c12)
    return fx, fy


@njit(**FAST)
def stop_loss(p, th2, th1d_minus):
    """ΔE2 of a sudden stop of link 1 with the cart held, eq. (19) [J]; always ≤ 0."""
    return stop_loss_trig(p, sincos(th2)[1], th1d_minus)


@njit(**FAST)
def velocity_jump(p, th2, th1d_minus, th2d_minus):
    """θ̇2⁺ after a sudden stop of link 1 with the cart held, eq. (17)."""
    m2, d2 = p[M2], p[D2]
    j2 = p[I2] + m2 * d2 * d2
    return th2d_minus + (1.0 + m2 * p[L1] * d2 * sincos(th2)[1] / j2) * th1d_minus


@njit(**INLINE)
def _rk4(p, stage, x, xd, th1, th1d, th2, th2d, u1, u2, h):
    """The classical RK4 step, written once. ``stage(tr, th1, th2, d1, d2)`` gives the stages'
    trigonometry from the start's ``tr``: :func:`_stage_shifted` (angle sums, for
    :func:`rk4_step`) or :func:`_stage_direct` (branch-free, for loops that vectorize across
    runs); numba compiles each choice on its own, with nothing of the other."""
    tr = trig(th1, th2)
    b0 = p[B0]
    a1, b1, c1 = accelerations_trig(p, tr, th1d, th2d, u1 - b0 * xd, u2)
    hh = 0.5 * h
    d1, d2 = hh * th1d, hh * th2d
    xd2 = xd + hh * a1  # (the stage positions of the cart do not enter the derivative)
    t12, t1d2 = th1 + d1, th1d + hh * b1
    t22, t2d2 = th2 + d2, th2d + hh * c1
    tr2 = stage(tr, t12, t22, d1, d2)
    a2, b2, c2 = accelerations_trig(p, tr2, t1d2, t2d2, u1 - b0 * xd2, u2)
    d1, d2 = hh * t1d2, hh * t2d2
    xd3 = xd + hh * a2
    t13, t1d3 = th1 + d1, th1d + hh * b2
    t23, t2d3 = th2 + d2, th2d + hh * c2
    tr3 = stage(tr, t13, t23, d1, d2)
    a3, b3, c3 = accelerations_trig(p, tr3, t1d3, t2d3, u1 - b0 * xd3, u2)
    d1, d2 = h * t1d3, h * t2d3
    xd4 = xd + h * a3
    t14, t1d4 = th1 + d1, th1d + h * b3
    t24, t2d4 = th2 + d2, th2d + h * c3
    tr4 = stage(tr, t14, t24, d1, d2)
    a4, b4, c4 = accelerations_trig(p, tr4, t1d4, t2d4, u1 - b0 * xd4, u2)
    s = h / 6.0
    return (x + s * (xd + 2.0 * xd2 + 2.0 * xd3 + xd4),
            xd + s * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
            th1 + s * (th1d + 2.0 * t1d2 + 2.0 * t1d3 + t1d4),
            th1d + s * (b1 + 2.0 * b2 + 2.0 * b3 + b4),
            th2 + s * (th2d + 2.0 * t2d2 + 2.0 * t2d3 + t2d4),
            th2d + s * (c1 + 2.0 * c2 + 2.0 * c3 + c4))


@njit(**INLINE)
def _stage_shifted(tr, th1, th2, d1, d2):
    """The stage trigonometry of :func:`rk4_step`: :func:`trig_shifted`."""
    return trig_shifted(tr, th1, th2, d1, d2)


@njit(**INLINE)
def _stage_direct(tr, th1, th2, d1, d2):
    """The stage trigonometry of :func:`rk4_step_direct`: :func:`trig` of the stage angles."""
    return trig(th1, th2)


@njit(**FAST)
def rk4_step(p, x, xd, th1, th1d, th2, th2d, u1, u2, h):
    """One classical Runge–Kutta step of length h with the inputs held: returns the new state.

    The trigonometric values of the stages come from those of the step's start by
    :func:`trig_shifted` (the same equations, evaluated at the stage angles).
    """
    return _rk4(p, _stage_shifted, x, xd, th1, th1d, th2, th2d, u1, u2, h)


@njit(**INLINE)
def rk4_step_direct(p, x, xd, th1, th1d, th2, th2d, u1, u2, h):
    """:func:`rk4_step` with every stage's trigonometry computed directly: straight-line code (no
    branch; :func:`trig` a call LLVM inlines) that numba inlines, so a loop over runs vectorizes."""
    return _rk4(p, _stage_direct, x, xd, th1, th1d, th2, th2d, u1, u2, h)
