"""An independent symbolic model of the DIPC, derived here from first principles with SymPy.

Nothing in this module imports dipc: it starts from the positions of the two centres of mass
(conventions of the ERRATA preamble: gravity along −Y, θ1 counter-clockwise from +X, θ2 relative
to link 1, joint 2 at (x + l1·C1, l1·S1), U = [u1, u2, 0]) and derives by Lagrange's equations

    d/dt ∂L/∂q̇ − ∂L/∂q = U,   L = T − V,

the inertia matrix A(q), the velocity terms B(q, q̇), the gravity terms G(q), the energies, and by
Newton–Euler (m2·a_COM2 = joint force + gravity) the joint force on link 2. The tests compare
dipc against these expressions, evaluated with ``sympy.lambdify``.
"""

from __future__ import annotations

import functools

import numpy as np
import sympy as sp

# parameter symbols, in the order of dipc.params.PARAM_FIELDS
m0, m1, m2, l1, l2, d1, d2, I1, I2, g = sp.symbols("m0 m1 m2 l1 l2 d1 d2 I1 I2 g", real=True)
PARAMS = (m0, m1, m2, l1, l2, d1, d2, I1, I2, g)
PARAM_NAMES = ("m0", "m1", "m2", "l1", "l2", "d1", "d2", "I1", "I2", "g")

t = sp.symbols("t", real=True)
# state and acceleration symbols, state order (x, ẋ, θ1, θ̇1, θ2, θ̇2)
x, xd, th1, th1d, th2, th2d = sp.symbols("x xd th1 th1d th2 th2d", real=True)
xdd, th1dd, th2dd = sp.symbols("xdd th1dd th2dd", real=True)
u1, u2 = sp.symbols("u1 u2", real=True)
STATE = (x, xd, th1, th1d, th2, th2d)
ACC = (xdd, th1dd, th2dd)


class Derivation:
    """All symbolic results (built once, see :func:`derive`)."""


@functools.lru_cache(maxsize=1)
def derive() -> Derivation:
    # time functions for the derivation
    X, T1, T2 = (sp.Function(n, real=True)(t) for n in ("X", "T1", "T2"))
    qf = (X, T1, T2)

    # positions of the centres of mass (ERRATA preamble) and of joint 2
    p1 = sp.Matrix([X + d1 * sp.cos(T1), d1 * sp.sin(T1)])
    pj2 = sp.Matrix([X + l1 * sp.cos(T1), l1 * sp.sin(T1)])
    p2 = pj2 + d2 * sp.Matrix([sp.cos(T1 + T2), sp.sin(T1 + T2)])
    v1 = p1.diff(t)
    v2 = p2.diff(t)
    om1 = T1.diff(t)
    om2 = T1.diff(t) + T2.diff(t)   # absolute angular velocity of link 2

    kin = (sp.Rational(1, 2) * m0 * X.diff(t) ** 2
           + sp.Rational(1, 2) * m1 * (v1.T * v1)[0] + sp.Rational(1, 2) * I1 * om1 ** 2
           + sp.Rational(1, 2) * m2 * (v2.T * v2)[0] + sp.Rational(1, 2) * I2 * om2 ** 2)
    pot = m1 * g * p1[1] + m2 * g * p2[1]
    lag = kin - pot

    # replace the time functions by plain symbols
    subs_dd = {X.diff(t, 2): xdd, T1.diff(t, 2): th1dd, T2.diff(t, 2): th2dd}
    subs_d = {X.diff(t): xd, T1.diff(t): th1d, T2.diff(t): th2d}
    subs_0 = {X: x, T1: th1, T2: th2}

    def plain(e):
        return sp.expand(e.subs(subs_dd).subs(subs_d).subs(subs_0))

    eom = []
    for q in qf:
        qd = q.diff(t)
        eom.append(plain(sp.diff(lag.diff(qd), t) - lag.diff(q)))
    eom = sp.Matrix(eom)                     # = A q̈ + B + G
    A = eom.jacobian(sp.Matrix(ACC))
    rest = sp.expand(eom - A * sp.Matrix(ACC))
    G = sp.Matrix([sp.expand(plain(pot).diff(q)) for q in (x, th1, th2)])
    B = sp.expand(rest - G)

    d = Derivation()
    # (no simplify: it is slow, and every comparison made with these is numerical)
    d.A = A
    d.B = B
    d.G = G
    d.U = sp.Matrix([u1, u2, 0])
    d.T = plain(kin)
    d.V = plain(pot)
    d.E_total = d.T + d.V
    # energy of link 2 alone, eq. (9)
    d.E2 = plain(sp.Rational(1, 2) * m2 * (v2.T * v2)[0] + sp.Rational(1, 2) * I2 * om2 ** 2
                 + m2 * g * p2[1])
    d.v2 = sp.Matrix([plain(c) for c in v2])
    d.v_joint2 = sp.Matrix([plain(c) for c in pj2.diff(t)])

    # Newton–Euler for link 2: m2·a_COM2 = F_joint + m2·(0, −g) ⇒ F_joint = m2·(a_COM2 + g·ĵ)
    a2 = sp.Matrix([plain(c) for c in p2.diff(t, 2)])
    F_joint = m2 * (a2 + sp.Matrix([0, g]))
    e_r = sp.Matrix([sp.cos(th1 + th2), sp.sin(th1 + th2)])      # along link 2
    e_t = sp.Matrix([-sp.sin(th1 + th2), sp.cos(th1 + th2)])     # normal to link 2 (ccw)
    d.F_joint = F_joint                                          # inertial (F_X, F_Y)
    d.Fx_link2 = sp.expand((F_joint.T * e_r)[0])               # along link 2, eq. (5)
    d.Fy_link2 = sp.expand((F_joint.T * e_t)[0])               # across link 2, eq. (6)
    # F: the component along the motion of joint 2 when the cart is held, (−S1, C1)
    d.F_along = sp.expand((F_joint.T * sp.Matrix([-sp.sin(th1), sp.cos(th1)]))[0])

    # analytic time derivative of an expression of the state, given the accelerations
    def rate(expr):
        s_dot = (xd, xdd, th1d, th1dd, th2d, th2dd)
        return sum(sp.diff(expr, s) * sd for s, sd in zip(STATE, s_dot, strict=True))

    d.E2_rate = sp.expand(rate(d.E2))
    d.E_total_rate = sp.expand(rate(d.E_total))
    return d


# ---- numerical faces -------------------------------------------------------------------------

def _p(params) -> tuple:
    return tuple(float(getattr(params, n)) for n in PARAM_NAMES)


@functools.cache
def _fn(name: str):
    d = derive()
    args = (PARAMS, STATE, ACC, (u1, u2))
    expr = getattr(d, name)
    return sp.lambdify(args, expr, modules="numpy", cse=True)


def _call(name, params, state, acc=(0.0, 0.0, 0.0), u=(0.0, 0.0)):
    val = _fn(name)(_p(params), tuple(state), tuple(acc), tuple(u))
    return np.array(val, dtype=float).squeeze() if isinstance(val, (list, tuple, np.ndarray)) \
        else float(val)


def mass_matrix(params, state) -> np.ndarray:
    return np.array(_call("A", params, state), dtype=float).reshape(3, 3)


def bias_vector(params, state) -> np.ndarray:
    return np.array(_call("B", params, state), dtype=float).reshape(3)


def gravity_vector(params, state) -> np.ndarray:
    return np.array(_call("G", params, state), dtype=float).reshape(3)


def forward_dynamics(params, state, u=(0.0, 0.0)) -> np.ndarray:
    """q̈ = A⁻¹(U − B − G), the linear solve done by numpy (not by dipc's cofactor formula)."""
    A = mass_matrix(params, state)
    rhs = np.array([u[0], u[1], 0.0]) - bias_vector(params, state) - gravity_vector(params, state)
    return np.linalg.solve(A, rhs)


def state_derivative(params, state, u=(0.0, 0.0)) -> np.ndarray:
    a = forward_dynamics(params, state, u)
    s = np.asarray(state, dtype=float)
    return np.array([s[1], a[0], s[3], a[1], s[5], a[2]])


def total_energy(params, state) -> float:
    return float(_call("E_total", params, state))


def link2_energy(params, state) -> float:
    return float(_call("E2", params, state))


def link2_energy_rate(params, state, acc) -> float:
    return float(_call("E2_rate", params, state, acc))


def total_energy_rate(params, state, acc) -> float:
    return float(_call("E_total_rate", params, state, acc))


def joint_force_inertial(params, state, acc) -> np.ndarray:
    """(F_X, F_Y): force of link 1 on link 2 at joint 2, inertial frame, Newton–Euler."""
    return np.array(_call("F_joint", params, state, acc), dtype=float).reshape(2)


def joint_force_link2(params, state, acc) -> tuple[float, float]:
    """(F_x, F_y) of eq. (5)–(6): the joint force in link 2's frame, Newton–Euler."""
    return float(_call("Fx_link2", params, state, acc)), float(_call("Fy_link2", params, state, acc))


def interaction_force(params, state, acc) -> float:
    """F of eq. (7): the joint force along the motion (−S1, C1) of joint 2, Newton–Euler."""
    return float(_call("F_along", params, state, acc))


def random_params(rng: np.random.Generator):
    """A physically sensible random parameter set (as a plain namespace with the field names)."""
    import types

    l1v = rng.uniform(0.1, 1.0)
    return types.SimpleNamespace(
        m0=rng.uniform(0.2, 5.0), m1=rng.uniform(0.05, 2.0), m2=rng.uniform(0.05, 2.0),
        l1=l1v, l2=rng.uniform(0.1, 1.0), d1=rng.uniform(0.05, 1.0) * l1v,
        d2=rng.uniform(0.05, 0.6), I1=rng.uniform(0.0, 0.05), I2=rng.uniform(0.0, 0.05),
        g=rng.uniform(1.0, 20.0))


def random_state(rng: np.random.Generator, vel: float = 6.0) -> np.ndarray:
    return np.array([rng.uniform(-1, 1), rng.uniform(-2, 2), rng.uniform(-np.pi, np.pi),
                     rng.uniform(-vel, vel), rng.uniform(-np.pi, np.pi), rng.uniform(-vel, vel)])
