"""The DIPC plant, eq. (1)–(19): the single source of truth for dynamics and energy.

All functions take a :class:`~dipc.params.Params` and a state ``(x, ẋ, θ1, θ̇1, θ2, θ̇2)`` (the order
of the paper's R_A; θ1 from the horizontal, counter-clockwise positive, upright π/2; θ2 relative
to link 1, upright 0; SI units). Energies accept a single state of shape (6,) or a stack (n, 6).
The equations themselves live once, in :mod:`dipc._physics`, and are compiled into the closed
loop; this module validates input and gives them an array-friendly face.
"""

from __future__ import annotations

import math

import numpy as np

from ...core import registry
from ...errors import ConfigError, ParameterError, StateError, field_error
from . import _physics as ph
from .params import Params

#: The target equilibrium (x, ẋ, θ1, θ̇1, θ2, θ̇2) = (0, 0, π/2, 0, 0, 0).
UPRIGHT = np.array([0.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0])

STATE_NAMES = ("x", "xd", "th1", "th1d", "th2", "th2d")
STATE_UNITS = ("m", "m/s", "rad", "rad/s", "rad", "rad/s")


def _p(params: Params) -> np.ndarray:
    if not isinstance(params, Params):
        raise field_error(ParameterError, "params", type(params).__name__, "a dipc.Params")
    return params.as_array()


def check_state(state, name: str = "state") -> np.ndarray:
    """Return ``state`` as a float array of shape (6,), or raise :class:`StateError` (the DIPC
    plant's own check, :meth:`dipc.core.plant.Plant.check_state`)."""
    return registry.plant("dipc").check_state(state, name)


def _states(state, name="state") -> tuple[np.ndarray, bool]:
    try:
        s = np.asarray(state, dtype=np.float64)
    except (TypeError, ValueError):   # not numbers: the one state's check says what is allowed
        s = np.empty(0)
    if s.ndim == 2 and s.shape[1] == 6:
        if not np.all(np.isfinite(s)):
            r, c = np.argwhere(~np.isfinite(s))[0]
            raise field_error(StateError, f"{name}[{r}].{STATE_NAMES[c]}", float(s[r, c]), "finite")
        return s, True
    return check_state(state, name)[None, :], False


def _check_u(u) -> tuple[float, float]:
    try:
        a = np.asarray(u, dtype=np.float64)
    except (TypeError, ValueError):
        raise field_error(StateError, "u", u, "two numbers (u1 [N], u2 [N·m])") from None
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise field_error(StateError, "u", u, "two finite numbers (u1 [N], u2 [N·m])")
    return float(a[0]), float(a[1])


def _scalar(v, name: str) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise field_error(StateError, name, v, "a number") from None
    if not math.isfinite(f):
        raise field_error(StateError, name, f, "finite")
    return f


def _acc(a) -> np.ndarray:
    try:
        arr = np.asarray(a, dtype=np.float64)
    except (TypeError, ValueError):
        raise field_error(StateError, "accelerations", a, "3 finite numbers (ẍ, θ̈1, θ̈2)") from None
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise field_error(StateError, "accelerations", arr.tolist(), "3 finite numbers (ẍ, θ̈1, θ̈2)")
    return arr


def mass_matrix(params: Params, th1: float, th2: float) -> np.ndarray:
    """Inertia matrix A(q), eq. (3)–(4): symmetric positive definite, 3×3."""
    a11, a12, a13, a22, a23, a33 = ph.mass_entries(_p(params), _scalar(th1, "th1"), _scalar(th2, "th2"))
    return np.array([[a11, a12, a13], [a12, a22, a23], [a13, a23, a33]])


def bias_vector(params: Params, state) -> np.ndarray:
    """Velocity terms B(q, q̇), eq. (4), with b1 corrected (ERRATA 1)."""
    s = check_state(state)
    return np.array(ph.bias_entries(_p(params), s[2], s[4], s[3], s[5]))


def gravity_vector(params: Params, th1: float, th2: float) -> np.ndarray:
    """Gravity terms G(q) = [0, g2, g3], eq. (4)."""
    g2, g3 = ph.gravity_entries(_p(params), _scalar(th1, "th1"), _scalar(th2, "th2"))
    return np.array([0.0, g2, g3])


def forward_dynamics(params: Params, state, u=(0.0, 0.0)) -> np.ndarray:
    """Accelerations (ẍ, θ̈1, θ̈2) = A⁻¹(U − B − G), eq. (1), (24); u = (u1 [N], u2 [N·m])."""
    s = check_state(state)
    u1, u2 = _check_u(u)
    return np.array(ph.accelerations(_p(params), *s, u1, u2))


def state_derivative(params: Params, state, u=(0.0, 0.0)) -> np.ndarray:
    """ds/dt = (ẋ, ẍ, θ̇1, θ̈1, θ̇2, θ̈2) for the state ``s`` and inputs ``u``."""
    s = check_state(state)
    xdd, t1dd, t2dd = forward_dynamics(params, s, u)
    return np.array([s[1], xdd, s[3], t1dd, s[5], t2dd])


def inverse_dynamics(params: Params, state, xdd: float, th1dd: float) -> tuple[float, float, float]:
    """Inputs for prescribed actuated accelerations: returns (u1, u2, θ̈2).

    θ̈2 comes from the passive (third) row of (1); u1, u2 from its first two rows.
    """
    s = check_state(state)
    return ph.actuated_inputs(_p(params), *s, _scalar(xdd, "xdd"), _scalar(th1dd, "th1dd"))


def link2_com_velocity(params: Params, state) -> np.ndarray:
    """Velocity (v2X, v2Y) of the centre of mass of link 2, eq. (10) [m/s]."""
    s = check_state(state)
    return np.array(ph.link2_com_velocity(_p(params), *s))


def link2_energy(params: Params, state):
    """E2, the total energy of link 2, eq. (9) [J]. ``state`` (6,) → float, (n, 6) → (n,)."""
    p = _p(params)
    s, many = _states(state)
    e = np.array([ph.link2_energy(p, *row) for row in s])
    return e if many else float(e[0])


def total_energy(params: Params, state):
    """Total mechanical energy [J]. ``state`` (6,) → float, (n, 6) → (n,)."""
    p = _p(params)
    s, many = _states(state)
    e = np.array([ph.total_energy(p, *row) for row in s])
    return e if many else float(e[0])


def E2T(params: Params) -> float:
    """E2T = m2·g·(l1 + d2), the potential energy of link 2 upright (Nomenclature) [J]."""
    _p(params)
    return params.E2T


def interaction_force(params: Params, state, u=None, accelerations=None) -> float:
    """F, eq. (7) corrected (ERRATA 3): the joint force on link 2 along the motion of joint 2.

    Give either the inputs ``u`` (the accelerations follow from the forward dynamics) or the
    accelerations (ẍ, θ̈1, θ̈2) directly. Ė2 = F·l1·θ̇1 + ẋ·F_X (eq. (11), ERRATA 8).
    """
    s = check_state(state)
    if accelerations is None:
        accelerations = forward_dynamics(params, s, (0.0, 0.0) if u is None else u)
    a = _acc(accelerations)
    return ph.interaction_force(_p(params), *s, a[0], a[1], a[2])


def joint_force_link2(params: Params, state, accelerations) -> tuple[float, float]:
    """(F_x, F_y) on link 2 at joint 2 in link 2's frame, eq. (5)–(6) (ERRATA 2)."""
    s = check_state(state)
    a = _acc(accelerations)
    return ph.joint_force_link2(_p(params), *s, a[0], a[1], a[2])


def stop_loss(params: Params, th2: float, th1d_minus: float) -> float:
    """ΔE2 ≤ 0 of a sudden stop of link 1 with the cart held, eq. (19) [J]."""
    return ph.stop_loss(_p(params), _scalar(th2, "th2"), _scalar(th1d_minus, "th1d_minus"))


def velocity_jump(params: Params, th2: float, th1d_minus: float, th2d_minus: float) -> float:
    """θ̇2⁺ just after a sudden stop of link 1 with the cart held, eq. (17) [rad/s]."""
    return ph.velocity_jump(_p(params), _scalar(th2, "th2"), _scalar(th1d_minus, "th1d_minus"),
                            _scalar(th2d_minus, "th2d_minus"))


def equilibrium_input(params: Params, state) -> np.ndarray:
    """Inputs (u1, u2) that hold a state at rest; raises if no input can (g3 ≠ 0 or moving)."""
    s = check_state(state)
    if np.any(np.abs(s[[1, 3, 5]]) > 0.0):
        raise field_error(ConfigError, "state velocities", s[[1, 3, 5]].tolist(), "zero at an equilibrium")
    g2, g3 = ph.gravity_entries(_p(params), s[2], s[4])
    if abs(g3) > 1e-9 * max(1.0, params.m2 * params.g * params.d2):
        raise field_error(ConfigError, "state", s.tolist(),
                          "an equilibrium: link 2 vertical (cos(θ1+θ2) = 0) so that g3 = 0")
    return np.array([0.0, g2])


def linearize(params: Params, state=UPRIGHT, u=None) -> tuple[np.ndarray, np.ndarray]:
    """Exact linearization ds/dt ≈ A_lin·δs + B_lin·δu about an equilibrium (Sec. V step 1a).

    At rest (q̇ = 0) with q̈ = 0 the velocity terms B and the ∂A/∂q·q̈ term drop out, so
    ∂q̈/∂q = −A⁻¹·∂G/∂q, ∂q̈/∂q̇ = −A⁻¹·[b0·e1 0 0] (cart friction, 0 in the paper) and
    ∂q̈/∂u = A⁻¹·[e1 e2]; all analytic. ``u`` defaults to
    :func:`equilibrium_input`. Returns (A_lin 6×6, B_lin 6×2) in the state order of R_A.
    """
    s = check_state(state)
    u_eq = equilibrium_input(params, s)
    if u is not None:
        u1, u2 = _check_u(u)
        if abs(u1 - u_eq[0]) > 1e-9 or abs(u2 - u_eq[1]) > 1e-9:
            raise field_error(ConfigError, "u", [u1, u2],
                              f"the equilibrium input {u_eq.tolist()} for this state")
    p = params
    th1, th2 = s[2], s[4]
    s1, s12 = math.sin(th1), math.sin(th1 + th2)
    dg = np.zeros((3, 3))
    dg[1, 1] = -p.m1 * p.g * p.d1 * s1 - p.m2 * p.g * (p.l1 * s1 + p.d2 * s12)
    dg[1, 2] = dg[2, 1] = dg[2, 2] = -p.m2 * p.g * p.d2 * s12
    a_inv = np.linalg.inv(mass_matrix(params, th1, th2))
    a_lin = np.zeros((6, 6))   # rows and columns interleaved: (q, q̇) of each coordinate
    a_lin[0::2, 1::2] = np.eye(3)
    a_lin[1::2, 0::2] = -a_inv @ dg          # ∂q̈/∂q
    a_lin[1::2, 1] = -a_inv[:, 0] * p.b0     # ∂q̈/∂ẋ: the cart's friction −b0·ẋ (0 in the paper)
    b_lin = np.zeros((6, 2))
    b_lin[1::2] = a_inv[:, :2]               # ∂q̈/∂u
    return a_lin, b_lin


def positions(params: Params, state) -> dict[str, np.ndarray]:
    """Cartesian points for drawing: cart, joint 2, tip of link 2, centres of mass (n, 2) each."""
    s, _ = _states(state)
    x, th1, th2 = s[:, 0], s[:, 2], s[:, 4]
    cart = np.stack([x, np.zeros_like(x)], axis=1)
    j2 = cart + params.l1 * np.stack([np.cos(th1), np.sin(th1)], axis=1)
    u12 = np.stack([np.cos(th1 + th2), np.sin(th1 + th2)], axis=1)
    return {"cart": cart, "joint2": j2, "tip": j2 + params.l2 * u12,
            "com1": cart + params.d1 * np.stack([np.cos(th1), np.sin(th1)], axis=1),
            "com2": j2 + params.d2 * u12}
