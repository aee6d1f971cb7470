"""The friction at a passive joint in the impulse–momentum method's energy bookkeeping.

The method stops pumping when the passive link's energy after the predicted stop of the pumping
link reaches the energy of the top (Sec. V 3b). The method assumes a frictionless passive joint:
that energy then lasts over the coast. A passive joint with Coulomb friction ``c`` [N·m] and
viscous friction ``b`` [N·m·s/rad] takes, while the links below it are held and the passive
link swings through Δψ about its joint,

    ΔE = −c·|Δψ| − b·∫ψ̇² dt = −c·|Δψ| − b·∫|ψ̇| dψ          (docs/real-data.md, "Friction at the
                                                               passive joint")

and the rate along the way follows from the energy left: ½·J·ψ̇² = E − V(ψ), V(ψ) = m·g·d·sin ψ
(+ a constant), J the link's inertia about its joint. :func:`coast_loss` integrates that along
the path from the stop to the upright: exact (c·D) for Coulomb alone, RK4 in ψ for the viscous
part. Both supervisors (``dipc._control_core`` and ``dipc.controllers._impulse_kernels``) add it
to their energy target, so the termination reads E − stopping loss − friction loss ≥ E_T.
"""

from __future__ import annotations

import math

from dipc._util.jit import njit
from dipc._util.scalar import FAST
from dipc.plants.dipc import _physics as ph

HALF_PI = 0.5 * math.pi
TWO_PI = 2.0 * math.pi
#: RK4 steps in ψ for the viscous part (over at most a full turn)
N_STEPS = 24


@njit(**FAST)
def distance_to_top(psi, w):
    """How far [rad] the passive link turns, in the direction of ``w``, from its absolute angle
    ``psi`` (from horizontal, the paper's convention) to the upright ψ = π/2 (mod 2π)."""
    s = 1.0 if w >= 0.0 else -1.0
    return (s * (HALF_PI - psi)) % TWO_PI


@njit(**FAST)
def _rates(c, b, J, mgd, s, psi, kin):
    """(dK/du, dL/du) along the path u = s·(ψ − ψ0): the kinetic energy K and the loss L."""
    dl = c + b * math.sqrt(2.0 * max(kin, 0.0) / J)
    return -s * mgd * math.cos(psi) - dl, dl


@njit(**FAST)
def coast_loss(c, b, J, mgd, psi, w):
    """The energy [J ≥ 0] friction (Coulomb ``c``, viscous ``b``) takes from the passive link
    between now (absolute angle ``psi``, rate ``w``, the links below held) and its upright.

    ``J`` the link's inertia about its joint, ``mgd`` = m·g·d (its mass, gravity, the joint to
    centre-of-mass distance). Coulomb alone: c·D exactly (D = :func:`distance_to_top`); with
    viscous friction the kinetic energy K(ψ) is integrated with it (RK4, :data:`N_STEPS` steps);
    where K would fall below 0 (the link would turn back) it is taken as 0, so the predicted top
    energy then falls short of the top's potential. Zero friction: 0."""
    if c == 0.0 and b == 0.0:
        return 0.0
    d = distance_to_top(psi, w)
    if b == 0.0:
        return c * d
    s = 1.0 if w >= 0.0 else -1.0
    h = d / N_STEPS
    kin, loss = 0.5 * J * w * w, 0.0
    for i in range(N_STEPS):
        p0 = psi + s * h * i
        k1, l1 = _rates(c, b, J, mgd, s, p0, kin)
        k2, l2 = _rates(c, b, J, mgd, s, p0 + 0.5 * s * h, kin + 0.5 * h * k1)
        k3, l3 = _rates(c, b, J, mgd, s, p0 + 0.5 * s * h, kin + 0.5 * h * k2)
        k4, l4 = _rates(c, b, J, mgd, s, p0 + s * h, kin + h * k3)
        kin += h * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0
        loss += h * (l1 + 2.0 * l2 + 2.0 * l3 + l4) / 6.0
    return loss


@njit(**FAST)
def dipc_coast_loss(p, c, b, th1, th2, th2d):
    """:func:`coast_loss` of the DIPC's link 2 with link 1 held at ``th1`` (rate ``th2d`` of
    joint 2, then link 2's absolute rate): J = I2 + m2·d2², m·g·d = m2·g·d2 (eq. (9))."""
    if c == 0.0 and b == 0.0:
        return 0.0
    m2, d2 = p[ph.M2], p[ph.D2]
    return coast_loss(c, b, p[ph.I2] + m2 * d2 * d2, m2 * p[ph.G] * d2, th1 + th2, th2d)

