"""Scalar helpers every compiled kernel shares, whatever its plant: the compile options, a
branch-light sine and cosine, regularized friction and the angle wrap (they lived in the DIPC's
``_physics`` module, which 15 other modules imported only for them; issue 20)."""

from __future__ import annotations

import math

from .jit import njit

#: compile options of every kernel: FMA contraction allowed (no reassociation, no other fast-math
#: flags, so results stay IEEE apart from fused multiply-adds) and numpy's error model (a division
#: by zero gives inf/NaN, which the simulator reports as ``non_finite``, instead of raising).
FAST = {"fastmath": {"contract"}, "error_model": "numpy"}
#: the same, inlined into the caller at numba's IR level: the small kernels of the derivative,
#: so that an RK4 step is one straight-line body with no calls and no reference counting
INLINE = dict(FAST, inline="always")

# ---- sine and cosine -------------------------------------------------------------------------
# π/2 = PIO2_1 + PIO2_2 + PIO2_3 (+ 1e-37): the first two have 33 significant bits, so k·PIO2_1 and
# k·PIO2_2 are exact for |k| < 2^20 (|a| < 1.6e6).
_TWO_OVER_PI = 0.6366197723675814
_PIO2_1 = 1.5707963267341256
_PIO2_2 = 6.077100506303966e-11
_PIO2_3 = 2.0222662487959506e-21
_ROUND = 6755399441055744.0  # 1.5·2^52: (v + _ROUND) − _ROUND rounds v to an integer
# Taylor coefficients (−1)^k/(2k+1)! and (−1)^k/(2k)!; on |r| ≤ π/4 the first omitted terms are
# below 1e-19 (sine, r^19/19!) and 3e-18 (cosine, r^18/18!), far under half an ulp.
_S3, _S5, _S7, _S9 = -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362880.0
_S11, _S13, _S15, _S17 = -1.0 / 39916800.0, 1.0 / 6227020800.0, -1.0 / 1307674368000.0, \
    1.0 / 355687428096000.0
_C4, _C6, _C8, _C10 = 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40320.0, -1.0 / 3628800.0
_C12, _C14, _C16 = 1.0 / 479001600.0, -1.0 / 87178291200.0, 1.0 / 20922789888000.0


@njit(**INLINE)
def sincos(a):
    """(sin a, cos a): a = k·π/2 + r with |r| ≤ π/4, Taylor polynomials in r, quadrant by k.

    Within 2.3e-16 of ``math.sin``/``math.cos`` for |a| ≤ 1e6 (the reduction is exact there);
    beyond, the error grows like the spacing of the floats near a (the uncertainty of a itself).
    NaN or ±inf give NaN. Pure arithmetic, no calls and no branches that need a jump, so numba
    inlines it and loops over runs vectorize; plain Python (JIT off) computes the same.
    """
    k = (a * _TWO_OVER_PI + _ROUND) - _ROUND  # nearest integer (ties either way: harmless)
    r = ((a - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3
    z = r * r
    s = r + r * z * (_S3 + z * (_S5 + z * (_S7 + z * (_S9 + z * (_S11 + z * (_S13 + z * (
        _S15 + z * _S17)))))))
    c = 1.0 - 0.5 * z + z * z * (_C4 + z * (_C6 + z * (_C8 + z * (_C10 + z * (_C12 + z * (
        _C14 + z * _C16))))))
    q = k - 4.0 * ((k * 0.25 + _ROUND) - _ROUND)  # k mod 4 in {-2, -1, 0, 1, 2}
    odd = q == 1.0 or q == -1.0
    so = c if odd else s
    co = s if odd else c
    if q == 2.0 or q == -2.0 or q == -1.0:  # quadrants 2 and 3: sine negative
        so = -so
    if q == 1.0 or q == 2.0 or q == -2.0:  # quadrants 1 and 2: cosine negative
        co = -co
    return so, co


@njit(**INLINE)
def sincos_small(d):
    """(sin d, cos d) for a small |d| (≤ 0.05: error < 1e-17) by the leading Taylor terms."""
    z = d * d
    return d + d * z * (_S3 + z * (_S5 + z * _S7)), 1.0 - 0.5 * z + z * z * (_C4 + z * (_C6 + z * _C8))


#: the speed [m/s or rad/s] below which Coulomb friction is regularized: the friction of a
#: rig (dipc.rig) is c·tanh(v/V_STICK) + b·v, smooth enough for RK4 at the loop's steps
#: (its slope c/V_STICK, with the rig's c, keeps h·λ well inside RK4's stability region)
V_STICK = 0.01


@njit(**INLINE)
def friction(c, b, v):
    """The friction force (or torque) opposing a coordinate moving at ``v``: Coulomb ``c``
    (regularized below :data:`V_STICK`) and viscous ``b``; the generalized force is its negative.
    No Coulomb part, no tanh: a controller that knows no friction calls this every sample, and
    the tanh was 4 % of the instructions of the paper's run (callgrind)."""
    return (c * math.tanh(v / V_STICK) if c != 0.0 else 0.0) + b * v


@njit(**INLINE)
def wrap_angle(a):
    """Wrap an angle to (−π, π]."""
    two_pi = 2.0 * math.pi
    w = a - two_pi * math.floor((a + math.pi) / two_pi)
    if w <= -math.pi:
        w = math.pi
    return w
