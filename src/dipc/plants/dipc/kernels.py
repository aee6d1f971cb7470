"""The DIPC's kernels in the plant contract's form: tuples in, tuples out.

Thin faces of the hand-tuned equations of ``_physics.py`` (eq. (1)–(4), ERRATA 1), so the
one closed loop of :mod:`dipc.loop` integrates the DIPC exactly as 0.1 did. State
``(x, ẋ, θ1, θ̇1, θ2, θ̇2)``, inputs ``(u1, u2)``, parameters in ``dipc.params.PARAM_FIELDS`` order.
"""

from dipc._util.jit import njit
from dipc._util.scalar import INLINE
from dipc.plants.dipc import _physics as ph

# sizes, array ↔ tuple helpers and drawing points: the generated chain's (the same arithmetic)
from dipc.plants.generated.dipc import (  # noqa: F401  (the kernel module's names)
    N_INPUT,
    N_Q,
    N_STATE,
    friction_tuple,
    input_tuple,
    param_tuple,
    positions,
    state_tuple,
    store_input,
)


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
def _deriv_friction(p, s, u, f):
    """:func:`deriv` with the rig's friction at every coordinate (``f`` = (c, b) per coordinate,
    :func:`dipc._physics.friction`): generalized forces on x, θ1 and θ2 (θ2 relative: a torque
    at joint 2), eq. (1) with them on the right-hand side."""
    tr = ph.trig(s[2], s[4])
    xd, t1d, t2d = s[1], s[3], s[5]
    a11, a12, a13, a22, a23, a33 = ph.mass_entries_trig(p, tr)
    b1, b2, b3 = ph.bias_entries_trig(p, tr, t1d, t2d)
    g2, g3 = ph.gravity_entries_trig(p, tr)
    z1, z2, z3 = ph.solve_mass(a11, a12, a13, a22, a23, a33,
                               u[0] - p[ph.B0] * xd - b1 - ph.friction(f[0], f[1], xd),
                               u[1] - b2 - g2 - ph.friction(f[2], f[3], t1d),
                               -b3 - g3 - ph.friction(f[4], f[5], t2d))
    return (xd, z1, t1d, z2, t2d, z3)


@njit(**INLINE)
def rk4_step_friction(p, s, u, f, h):
    """One RK4 step of length ``h`` with the inputs held and the rig's friction ``f``: a loop over
    the four stages around one inlined derivative (four inlined copies cost a rig's loop several
    times the compile time), the written-out form's operations in its order (bit for bit)."""
    hh = 0.5 * h
    st = (s[0], s[1], s[2], s[3], s[4], s[5])
    acc = st
    for i in range(4):
        k = _deriv_friction(p, st, u, f)
        if i == 0:
            acc = k
        else:
            c = 1.0 if i == 3 else 2.0
            acc = (acc[0] + c * k[0], acc[1] + c * k[1], acc[2] + c * k[2], acc[3] + c * k[3],
                   acc[4] + c * k[4], acc[5] + c * k[5])
        if i < 3:
            w = h if i == 2 else hh
            st = (s[0] + w * k[0], s[1] + w * k[1], s[2] + w * k[2], s[3] + w * k[3],
                  s[4] + w * k[4], s[5] + w * k[5])
    h6 = h / 6.0
    return (s[0] + h6 * acc[0], s[1] + h6 * acc[1], s[2] + h6 * acc[2], s[3] + h6 * acc[3],
            s[4] + h6 * acc[4], s[5] + h6 * acc[5])
