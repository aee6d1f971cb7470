"""The DIPC's kernels in the plant contract's form: tuples in, tuples out.

Thin faces of the hand-tuned equations of :mod:`dipc._physics` (eq. (1)–(4), ERRATA 1), so the
one closed loop of :mod:`dipc.loop` integrates the DIPC exactly as 0.1 did. State
``(x, ẋ, θ1, θ̇1, θ2, θ̇2)``, inputs ``(u1, u2)``, parameters in ``dipc.params.PARAM_FIELDS`` order.
"""

from dipc import _physics as ph
from dipc._jit import njit
from dipc._physics import INLINE

N_STATE = 6
N_INPUT = 2


@njit(**INLINE)
def param_tuple(a):
    """The parameter array as a tuple of floats (registers, no reference counting)."""
    return ph.param_tuple(a)


@njit(**INLINE)
def state_tuple(a):
    return (a[0], a[1], a[2], a[3], a[4], a[5])


@njit(**INLINE)
def store_input(a, u):
    a[0], a[1] = u


@njit(**INLINE)
def input_tuple(a):
    return (a[0], a[1])


@njit(**INLINE)
def rk4_step(p, s, u, h):
    """One RK4 step of length ``h`` with the inputs held (:func:`dipc._physics.rk4_step`)."""
    return ph.rk4_step(p, s[0], s[1], s[2], s[3], s[4], s[5], u[0], u[1], h)


@njit(**INLINE)
def deriv(p, s, u):
    """The state derivative, eq. (1) solved for the accelerations (cart friction −b0·ẋ)."""
    a = ph.accelerations(p, s[0], s[1], s[2], s[3], s[4], s[5], u[0], u[1])
    return (s[1], a[0], s[3], a[1], s[5], a[2])


@njit(**INLINE)
def energy(p, s):
    """(kinetic, potential) energy of the whole DIPC, from :func:`dipc._physics.total_energy`
    (the potential is the total energy at rest in the same configuration)."""
    e = ph.total_energy(p, s[0], s[1], s[2], s[3], s[4], s[5])
    v = ph.total_energy(p, s[0], 0.0, s[2], 0.0, s[4], 0.0)
    return e - v, v


@njit(**INLINE)
def positions(p, s):
    """(cart, joint 2, tip of link 2) as a flat tuple (X0, Y0, X1, Y1, X2, Y2)."""
    s1, c1, s2, c2, s12, c12 = ph.trig(s[2], s[4])
    x1, y1 = s[0] + p[ph.L1] * c1, p[ph.L1] * s1
    return s[0], 0.0, x1, y1, x1 + p[ph.L2] * c12, y1 + p[ph.L2] * s12
