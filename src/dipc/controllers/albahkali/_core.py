"""The controllers' scalar core: Case I, Case II, LQR, approach, and the supervisor of Sec. V.

Like :mod:`dipc._physics` these are scalar functions compiled by numba and shared by the Python
controller classes (:mod:`dipc.control`) and the compiled closed loop (:mod:`dipc._sim_core`).
They call the model's core for every quantity of the plant (A, B, G, E2, the stopping loss):
no equation of the plant is written here.

The supervisor is a pure function of (configuration array, controller-state array, time,
measured state); its whole memory is the controller-state array ``cs``, so it can be saved,
copied and reset.

This file is also a template (:mod:`dipc._render`): :func:`dipc.controllers.albahkali._compiled.pruned_core`
renders it with ``FRICTION_LAWS = False`` for a controller whose settings leave the laws of a
joint 2 with friction off (:func:`uses_friction_laws`), so that its loop never compiles them.
"""

import math

from dipc._util.jit import njit
from dipc._util.scalar import FAST, INLINE
from dipc.controllers import _friction_budget as fb
from dipc.controllers import _supervisor as sv
from dipc.controllers._supervisor import (  # noqa: F401  (the shared slots it and its readers use)
    C_A1_MAX,
    C_DT,
    C_K2,
    C_PHI_TARGET,
    C_TOP_MARGIN,
    C_V_CATCH,
    C_W1,
    C_ZOH,
    S_DRAINS,
    S_MANEUVERS,
    S_MODE,
    S_PHI_TARGET,
    S_RETARGET,
    S_T_PUMP_END,
)
from dipc.plants.dipc import _physics as ph

# BINDINGS
# END BINDINGS
#: the laws of a joint 2 with friction compiled in: its coast loss, the locked catch, the
#: drive's kick (not in the paper; docs/real-data.md). The rendering with False (numba removes
#: every ``FRICTION_LAWS and …`` branch before typing) runs a configuration that leaves them off
FRICTION_LAWS = True

HALF_PI = 0.5 * math.pi

# ---- modes of the supervisor (the shared ones: dipc.controllers._supervisor) -------------
APPROACH, HOLD, DRIVE_CCW, DRIVE_CW, BRAKE, COAST = range(6)
BALANCE, DRAIN_CCW, DRAIN_CW = 6, 7, 8
MODE_NAMES = sv.MODE_NAMES + ("balance", "drain_ccw", "drain_cw")
INIT = sv.INIT  # before the first step: the first step picks balance, approach or hold
#: the locked catch's alignment pushes link 2 back towards link 1 up to this rate [rad/s]: the
#: joint's Coulomb friction then stops it within ALIGN_RATE²/(2·c/J2) (6 mrad at 0.05 N·m)
ALIGN_RATE = 0.3
#: the drive's kick (SwingUpConfig.drive_kick) acts while |θ̇2| < KICK_RATE [rad/s], with
#: |θ̈1| ≤ KICK_ACC [rad/s²] (where a23 → 0 no finite θ̈1 reaches the torque)
KICK_RATE, KICK_ACC = 0.3, 60.0

# ---- layout of the configuration array: the shared block, then the paper's own slots -------
(C_E2T, C_V_LOST, C_WX, C_AX_MAX, C_X_TOL, C_XD_TOL, C_U1_MAX, C_U2_MAX, C_FC_X, C_FV_X,
 C_FC_1, C_FV_1, C_FC_2, C_FV_2, C_LOCK_ANGLE, C_LOCK_RATE, C_LOCK_SHIFT, C_ALIGN) = range(
    sv.N_CFG, sv.N_CFG + 18)
C_KL = sv.N_CFG + 18   # the locked plant's LQR gain, 2×4 row by row (locked.locked_design)
C_RELEASE = sv.N_CFG + 26   # the alignment, once begun, pushes until |θ2| < this (0: none)
C_HOLD = sv.N_CFG + 27      # the locked catch keeps the joint torque it needs within this·c
C_KICK = sv.N_CFG + 28      # Case I asks a still link 2's joint for at least this·c (0: never)
C_KB = sv.N_CFG + 29   # the bound locked gain, 2×4 row by row, while the hold binds (0: none)
N_CFG = sv.N_CFG + 37

# ---- layout of the controller-state array: the shared slots, then the paper's own ----------
S_T_BALANCE, S_N_LOST, S_ALIGNING = sv.N_MEM, sv.N_MEM + 1, sv.N_MEM + 2
N_STATE = sv.N_MEM + 3


def uses_friction_laws(cfg) -> bool:
    """Does a configuration array ask for a law of a joint 2 with friction: the coast loss
    (``friction_joint2``), the locked catch (``lock_angle``) or the drive's kick
    (``drive_kick``)? Else the supervisor rendered with ``FRICTION_LAWS = False`` runs it
    sample for sample as this one does."""
    return bool(cfg[C_FC_2] != 0.0 or cfg[C_FV_2] != 0.0 or cfg[C_LOCK_ANGLE] > 0.0
                or cfg[C_KICK] > 0.0)


@njit(**FAST)
def reset_memory(cfg, cs):
    """Clear the controller state: mode INIT, no maneuvers, times not yet come (NaN)."""
    sv.reset_memory(cfg, cs)
    cs[S_T_BALANCE] = math.nan
    cs[S_ALIGNING] = 0.0


@njit(**FAST)
def case1_accelerations(p, k1, k2, x, xd, th1, th1d, th2, th2d):
    """(ẍ, θ̈1) of Case I: the cart held by (23), link 1 driven so that (21) holds.

    Substituting the passive row of (1) into (21) gives (ERRATA 9)
    θ̈1 = [g·C1 − d2·w²·S2 − d2·C2·(a13·ẍ + b3 + g3)/a33] / [l1·(k1 + m2·d2²·C2²/a33)],
    whose denominator never vanishes for k1 > 0 (nor for k1 < −m2·d2²/a33).
    """
    tr = ph.trig(th1, th2)   # once for A, B and G (each of the angle forms would redo it)
    _, _, a13, _, _, a33 = ph.mass_entries_trig(p, tr)
    _, _, b3 = ph.bias_entries_trig(p, tr, th1d, th2d)
    _, g3 = ph.gravity_entries_trig(p, tr)
    m2, l1, d2, g = p[ph.M2], p[ph.L1], p[ph.D2], p[ph.G]
    c2 = math.cos(th2)
    w = th1d + th2d
    xdd = -k2 * xd
    num = g * math.cos(th1) - d2 * w * w * math.sin(th2) - d2 * c2 * (a13 * xdd + b3 + g3) / a33
    den = l1 * (k1 + m2 * d2 * d2 * c2 * c2 / a33)
    return xdd, num / den


@njit(**FAST)
def case1_inputs(p, k1, k2, x, xd, th1, th1d, th2, th2d):
    """(u1b, u2c) of Case I by a direct solve (no division by a¹²; the form the supervisor uses).

    The prescribed accelerations (23) and (21) are fed to the model's inverse dynamics, which is
    the solution of the 2×2 linear system in (u1, u2) that (29)–(30) solve in closed form.
    """
    xdd, th1dd = case1_accelerations(p, k1, k2, x, xd, th1, th1d, th2, th2d)
    u1, u2, _ = ph.actuated_inputs(p, x, xd, th1, th1d, th2, th2d, xdd, th1dd)
    return u1, u2


@njit(**FAST)
def case2_inputs(p, k2, k3, x, xd, th1, th1d, th2, th2d):
    """(u1b, u2b) of Case II (brake and hold): ẍ = −k2·ẋ (23), θ̈1 = −k3·θ̇1 (31), direct solve."""
    u1, u2, _ = ph.actuated_inputs(p, x, xd, th1, th1d, th2, th2d, -k2 * xd, -k3 * th1d)
    return u1, u2


@njit(**FAST)
def _inverse_entries(p, x, xd, th1, th1d, th2, th2d):
    """Entries a^ij of A⁻¹ (25) and h = −A⁻¹(B + G) (28), for the closed forms."""
    tr = ph.trig(th1, th2)
    a11, a12, a13, a22, a23, a33 = ph.mass_entries_trig(p, tr)
    b1, b2, b3 = ph.bias_entries_trig(p, tr, th1d, th2d)
    g2, g3 = ph.gravity_entries_trig(p, tr)
    i11, i12, i13 = ph.solve_mass(a11, a12, a13, a22, a23, a33, 1.0, 0.0, 0.0)
    _, i22, i23 = ph.solve_mass(a11, a12, a13, a22, a23, a33, 0.0, 1.0, 0.0)
    h1, h2, h3 = ph.solve_mass(a11, a12, a13, a22, a23, a33, -b1 - p[ph.B0] * xd, -b2 - g2, -b3 - g3)
    return i11, i12, i13, i22, i23, h1, h2, h3


@njit(**FAST)
def limited_inputs(p, cfg, x, xd, th1, th1d, th2, th2d, xdd, th1dd, u1, u2):
    """Inputs within the actuator limits the controller knows, keeping the most important law.

    Unlimited inputs are returned unchanged. When u2 would exceed its limit it is clipped and u1
    is solved again so that the cart still follows its law ẍ = xdd (the cart is held first);
    when u1 would then exceed its limit it is clipped and u2 is solved again for link 1's law
    θ̈1 = th1dd (and clipped). A⁻¹ and h come from the model (24)–(28).
    """
    u1m, u2m = cfg[C_U1_MAX], cfg[C_U2_MAX]
    if abs(u1) <= u1m and abs(u2) <= u2m:
        return u1, u2
    i11, i12, _, i22, _, h1, h2, _ = _inverse_entries(p, x, xd, th1, th1d, th2, th2d)
    if abs(u2) > u2m:
        u2 = _clip(u2, u2m)
        u1 = (xdd - h1 - i12 * u2) / i11
    if abs(u1) > u1m:
        u1 = _clip(u1, u1m)
        u2 = _clip((th1dd - h2 - i12 * u1) / i22, u2m)
    return u1, u2


@njit(**FAST)
def case1_inputs_closed(p, k1, k2, x, xd, th1, th1d, th2, th2d, printed_n4):
    """(u1b, u2c) of Case I by the closed forms (29)–(30), N4 corrected (ERRATA 4).

    ``printed_n4=True`` uses the misprinted N4 (a²² in the denominator) for the errata test.
    Divides by a¹², which vanishes near horizontal link 1 (ERRATA 9): use :func:`case1_inputs`.
    """
    i11, i12, i13, i22, i23, h1, h2, h3 = _inverse_entries(p, x, xd, th1, th1d, th2, th2d)
    l1, d2, g = p[ph.L1], p[ph.D2], p[ph.G]
    c2, s2 = math.cos(th2), math.sin(th2)
    w = th1d + th2d
    q = k1 * l1 * i22 - d2 * c2 * (i22 + i23)
    n1 = d2 * c2 * (h2 + h3) - d2 * w * w * s2 + g * math.cos(th1) - k1 * l1 * h2
    n2 = q * (k2 * xd + h1) / i12
    n3 = k1 * l1 * i12 - d2 * c2 * (i12 + i13)
    n4 = -(i11 / (i22 if printed_n4 else i12)) * q
    u1 = (n1 + n2) / (n3 + n4)
    u2 = -(k2 * xd + h1 + i11 * u1) / i12
    return u1, u2


@njit(**FAST)
def case2_inputs_closed(p, k2, k3, x, xd, th1, th1d, th2, th2d):
    """(u1b, u2b) of Case II by the closed forms (32)–(33)."""
    i11, i12, _, i22, _, h1, h2, _ = _inverse_entries(p, x, xd, th1, th1d, th2, th2d)
    u1 = (-i12 * (k3 * th1d + h2) + i22 * (k2 * xd + h1)) / (i12 * i12 - i11 * i22)
    u2 = -(k2 * xd + h1 + i11 * u1) / i12
    return u1, u2


@njit(**FAST)
def upright_error(x, xd, th1, th1d, th2, th2d):
    """Error from (0, 0, π/2, 0, 0, 0) with both angles wrapped to (−π, π]."""
    return (x, xd, ph.wrap_angle(th1 - HALF_PI), th1d, ph.wrap_angle(th2), th2d)


@njit(**FAST)
def lqr_inputs(K, x, xd, th1, th1d, th2, th2d):
    """u = −K·e, e the wrapped error from the upright (Sec. V step 4)."""
    e0, e1, e2, e3, e4, e5 = upright_error(x, xd, th1, th1d, th2, th2d)
    u1 = -(K[0, 0] * e0 + K[0, 1] * e1 + K[0, 2] * e2 + K[0, 3] * e3 + K[0, 4] * e4 + K[0, 5] * e5)
    u2 = -(K[1, 0] * e0 + K[1, 1] * e1 + K[1, 2] * e2 + K[1, 3] * e3 + K[1, 4] * e4 + K[1, 5] * e5)
    return u1, u2


@njit(**FAST)
def cost_to_go(P, x, xd, th1, th1d, th2, th2d):
    """V(e) = eᵀ·P·e, the LQR cost-to-go of the wrapped error (the catch region is V ≤ level)."""
    e0, e1, e2, e3, e4, e5 = upright_error(x, xd, th1, th1d, th2, th2d)
    # the 36 terms e_i·P_ij·e_j in the order i, j (unrolled: no indexing of a tuple by a variable)
    v = _quad_row(P, 0, e0, 0.0, e0, e1, e2, e3, e4, e5)
    v = _quad_row(P, 1, e1, v, e0, e1, e2, e3, e4, e5)
    v = _quad_row(P, 2, e2, v, e0, e1, e2, e3, e4, e5)
    v = _quad_row(P, 3, e3, v, e0, e1, e2, e3, e4, e5)
    v = _quad_row(P, 4, e4, v, e0, e1, e2, e3, e4, e5)
    return _quad_row(P, 5, e5, v, e0, e1, e2, e3, e4, e5)


@njit(**FAST)
def _quad_row(P, i, ei, v, e0, e1, e2, e3, e4, e5):
    """v + Σ_j e_i·P_ij·e_j, summed in the order j = 0 … 5."""
    v += ei * P[i, 0] * e0
    v += ei * P[i, 1] * e1
    v += ei * P[i, 2] * e2
    v += ei * P[i, 3] * e3
    v += ei * P[i, 4] * e4
    v += ei * P[i, 5] * e5
    return v


_clip = sv.clip


@njit(**FAST)
def approach_accelerations(cfg, phi_target, x, xd, th1, th1d):
    """(ẍ, θ̈1) of the approach: critically damped toward x = 0, θ1 = π/2 + phi_target, clipped."""
    wx, w1 = cfg[C_WX], cfg[C_W1]
    axd = _clip(-wx * wx * x - 2.0 * wx * xd, cfg[C_AX_MAX])
    e1 = ph.wrap_angle(th1 - HALF_PI - phi_target)
    a1d = _clip(-w1 * w1 * e1 - 2.0 * w1 * th1d, cfg[C_A1_MAX])
    return axd, a1d


@njit(**FAST)
def approach_inputs(p, cfg, phi_target, x, xd, th1, th1d, th2, th2d):
    """Step 2 of Sec. V: cart to the origin, link 1 to rest at π/2 + phi_target.

    Collocated inverse dynamics: ẍ and θ̈1 are prescribed critically damped (natural frequencies
    ``wx``, ``w1``, clipped at ``ax_max``, ``a1_max``) and u follows from the model's inverse
    dynamics. A is positive definite everywhere, so the law has no singularity, also when link 1
    passes horizontal; the angle error is wrapped, so link 1 takes the shorter way up.
    """
    axd, a1d = approach_accelerations(cfg, phi_target, x, xd, th1, th1d)
    u1, u2, _ = ph.actuated_inputs(p, x, xd, th1, th1d, th2, th2d, axd, a1d)
    return u1, u2


@njit(**FAST)
def energy_target(p, cfg, cs, phi):
    """The energy at which pumping stops, for link 1 coming to rest at π/2 + phi.

    Sec. V 3b: E2T. After a coast in which link 2 passed its top (or turned back) without being
    caught, the target becomes the potential energy of link 2 upright over link 1 held at phi,
    plus a small margin, so that link 2 arrives at the top slowly (``top_margin``).
    """
    if cs[S_RETARGET] < 0.5:
        return cfg[C_E2T]
    th1 = HALF_PI + phi
    return ph.link2_energy(p, 0.0, 0.0, th1, 0.0, HALF_PI - th1, 0.0) + cfg[C_TOP_MARGIN]


@njit(**INLINE)
def energy_after_stop(p, x, xd, th1, th1d, th2, th2d):
    """E2 after an impulsive stop of link 1 now: E2 minus the predicted stopping loss (19)."""
    E2 = ph.link2_energy(p, x, xd, th1, th1d, th2, th2d)
    return E2 + ph.stop_loss(p, th2, th1d)


@njit(**INLINE)
def _coast_missed(cfg, cs, t, th1, th1d, th2, th2d):
    """In COAST: has link 2 passed its top, or turned back, without being caught?"""
    psi = ph.wrap_angle(th1 + th2 - HALF_PI)  # link 2's angle from upright (absolute)
    return sv.coast_missed(cfg, cs, t, psi, th1d + th2d, th1d)


@njit(**INLINE)
def _enter(cs, new, t):
    """Book-keeping of a mode switch (:func:`dipc.controllers._supervisor.enter`), and the time
    of the catch."""
    sv.enter(cs, new, t, DRAIN_CCW)
    if new == BALANCE:
        cs[S_T_BALANCE] = t


@njit(**INLINE)
def _first_mode(cfg, P, cs, t, phi, y):
    """The first step's mode: BALANCE inside the catch region, else the shared rule (the cart
    at home counts as held)."""
    x, xd, th1, th1d, th2, th2d = y
    if cost_to_go(P, x, xd, th1, th1d, th2, th2d) <= cfg[C_V_CATCH]:
        _enter(cs, BALANCE, t)
        return BALANCE
    held = abs(xd) < cfg[C_XD_TOL] and abs(x) < cfg[C_X_TOL]
    return sv.first_mode(cfg, cs, t, held, th1d, phi, DRAIN_CCW)


@njit(**INLINE)
def _hold_next(p, cfg, P, cs, t, phi, y):
    """From HOLD: drive, drain, coast, approach or stay (Sec. V step 3a-b), by the shared rules
    on this model's E2, Case I and catch region."""
    x, xd, th1, th1d, th2, th2d = y
    E2 = ph.link2_energy(p, x, xd, th1, th1d, th2, th2d)
    target = energy_target(p, cfg, cs, phi)
    if FRICTION_LAWS:   # joint 2's friction (dipc_coast_loss is 0.0 without one)
        target += fb.dipc_coast_loss(p, cfg[C_FC_2], cfg[C_FV_2], th1, th2, th1d + th2d)
    k1, base = sv.rest_gain(cfg, cs, E2, target, DRAIN_CCW)
    if base != COAST:
        _, a1 = case1_accelerations(p, k1, cfg[C_K2], x, xd, th1, th1d, th2, th2d)
        return sv.rest_start(cfg, cs, t, phi, a1, base)
    return sv.coast_or_upright(cfg, cs, cost_to_go(P, x, 0.0, th1, 0.0, HALF_PI - th1, 0.0))


@njit(**INLINE)
def _pump_next(p, cfg, cs, t, mode, phi, y):
    """In a maneuver: the shared rule on E2 after the stop (19), the stop point and the energy
    target there; Case I is evaluated only when the rule asks whether |θ̇1| peaked."""
    x, xd, th1, th1d, th2, th2d = y
    after_stop = energy_after_stop(p, x, xd, th1, th1d, th2, th2d)
    stop_at = phi + sv.stop_distance(cfg, th1d)
    loss = 0.0   # joint 2's friction over the coast after the stop: the jump asked only then
    if FRICTION_LAWS and (cfg[C_FC_2] != 0.0 or cfg[C_FV_2] != 0.0):
        loss = fb.dipc_coast_loss(p, cfg[C_FC_2], cfg[C_FV_2], th1, th2,
                                  ph.velocity_jump(p, th2, th1d, th2d))
    target = energy_target(p, cfg, cs, stop_at) + loss
    new = sv.pump_next(cfg, cs, t, mode, after_stop, target, stop_at, th1d, DRAIN_CCW)
    if new == sv.PEAK:
        k1 = sv.gain_of(cfg, mode, DRAIN_CCW)
        _, a1 = case1_accelerations(p, k1, cfg[C_K2], x, xd, th1, th1d, th2, th2d)
        new = sv.peak_next(mode, a1, th1d)
    return new


@njit(**INLINE)
def _next_mode(p, cfg, P, cs, t, mode, phi, y):
    """The mode after this sample: the catch's rules (balance, lost, caught coasting), else sv's."""
    x, xd, th1, th1d, th2, th2d = y
    if mode == BALANCE:
        if cost_to_go(P, x, xd, th1, th1d, th2, th2d) > cfg[C_V_LOST]:
            cs[S_N_LOST] += 1.0
            cs[S_PHI_TARGET] = cfg[C_PHI_TARGET]
            return APPROACH
        return BALANCE
    if mode == APPROACH:
        held = abs(x) < cfg[C_X_TOL] and abs(xd) < cfg[C_XD_TOL]
        return sv.approach_next(cfg, cs, held, phi, th1d)
    if mode == HOLD:
        return _hold_next(p, cfg, P, cs, t, phi, y)
    if mode == BRAKE:
        return sv.brake_next(cfg, cs, t, th1d)
    if mode == COAST:
        if cost_to_go(P, x, xd, th1, th1d, th2, th2d) <= cfg[C_V_CATCH]:
            return BALANCE
        return sv.after_coast(cs, _coast_missed(cfg, cs, t, th1, th1d, th2, th2d))
    return _pump_next(p, cfg, cs, t, mode, phi, y)


@njit(**FAST)
def locked_inputs(cfg, x, xd, th1, th1d, th2):
    """The locked plant's LQR (``locked.locked_design``) about its upright with link 2 stuck at
    θ2: link 1 at π/2 + shift·θ2, where the bodies' centre of mass is over joint 1."""
    return locked_gain_inputs(cfg, C_KL, x, xd, th1, th1d, th2)


@njit(**FAST)
def locked_gain_inputs(cfg, k, x, xd, th1, th1d, th2):
    """:func:`locked_inputs` with the gain in cfg[k:k + 8] (the locked one, or the bound one)."""
    e2 = ph.wrap_angle(th1 - HALF_PI) - cfg[C_LOCK_SHIFT] * ph.wrap_angle(th2)
    u1 = -(cfg[k] * x + cfg[k + 1] * xd + cfg[k + 2] * e2 + cfg[k + 3] * th1d)
    u2 = -(cfg[k + 4] * x + cfg[k + 5] * xd + cfg[k + 6] * e2 + cfg[k + 7] * th1d)
    return u1, u2


@njit(**FAST)
def locked_friction(p, x, xd, th1, th1d, th2, u1, u2):
    """(f, ∂f/∂u1, ∂f/∂u2): the friction torque at joint 2 (as it enters the passive row, −f)
    that keeps link 2 stuck to link 1 under the inputs (u1, u2) — the locked plant's (ẍ, θ̈1)
    from the cart's and link 1's rows with θ̈2 = θ̇2 = 0, put into the passive row."""
    tr = ph.trig(th1, th2)
    a11, a12, a13, a22, a23, _ = ph.mass_entries_trig(p, tr)
    b1, b2, b3 = ph.bias_entries_trig(p, tr, th1d, 0.0)
    g2, g3 = ph.gravity_entries_trig(p, tr)
    det = a11 * a22 - a12 * a12
    r1 = u1 - b1 - p[ph.B0] * xd   # the cart's viscous friction of the model, as in (28)
    xdd = (a22 * r1 - a12 * (u2 - b2 - g2)) / det
    th1dd = (a11 * (u2 - b2 - g2) - a12 * r1) / det
    f = -(a13 * xdd + a23 * th1dd + b3 + g3)
    return f, -(a13 * a22 - a23 * a12) / det, -(a23 * a11 - a13 * a12) / det


@njit(**FAST)
def aligning_inputs(cfg, lim, th2, th2d, f, d1, d2, u1, u2):
    """The locked catch's inputs plus the push that makes link 2 slip back towards link 1:
    while |θ2| > ``lim`` (lock_align, or lock_release once begun: :func:`note_alignment`)
    and link 2 is not already slipping back at ALIGN_RATE, the input along the gradient
    (d1, d2) of the friction ``f`` the locked plant needs that makes it −sgn θ2·1.5·c, beyond
    what the joint holds (c its known Coulomb level)."""
    s = 1.0 if th2 > 0.0 else -1.0
    if abs(th2) <= lim or -s * th2d > ALIGN_RATE:
        return u1, u2
    lam = (-s * 1.5 * cfg[C_FC_2] - f) / (d1 * d1 + d2 * d2)
    return u1 + lam * d1, u2 + lam * d2


@njit(**FAST)
def holding_inputs(cfg, f, d1, d2, u1, u2):
    """The locked catch's inputs moved along the gradient (d1, d2) of the joint torque ``f``
    the locked plant needs until |f| ≤ lock_hold·c: link 2 then stays stuck, the plant the
    locked design assumes."""
    fmax = cfg[C_HOLD] * cfg[C_FC_2]
    if abs(f) <= fmax:
        return u1, u2
    lam = ((fmax if f > 0.0 else -fmax) - f) / (d1 * d1 + d2 * d2)
    return u1 + lam * d1, u2 + lam * d2


@njit(**FAST)
def slip_aware_inputs(p, cfg, cs, y, th2):
    """The locked catch with its push's hysteresis (:func:`note_alignment`) and, outside the
    push, the joint torque it needs held within lock_hold·c (:func:`holding_inputs`), plus
    the known friction; ``th2`` wrapped."""
    x, xd, th1, th1d, _, th2d = y
    u1, u2 = locked_inputs(cfg, x, xd, th1, th1d, th2)
    f, d1, d2 = locked_friction(p, x, xd, th1, th1d, th2, u1, u2)
    if cfg[C_KB] != 0.0 and abs(f) > cfg[C_HOLD] * cfg[C_FC_2]:
        # the joint would not hold: the bound gain, which asks it for less (lock_bound_torque)
        u1, u2 = locked_gain_inputs(cfg, C_KB, x, xd, th1, th1d, th2)
        f, d1, d2 = locked_friction(p, x, xd, th1, th1d, th2, u1, u2)
    lim = cfg[C_RELEASE] if cs[S_ALIGNING] > 0.5 else cfg[C_ALIGN]
    if cfg[C_ALIGN] > 0.0:
        u1, u2 = aligning_inputs(cfg, lim, th2, th2d, f, d1, d2, u1, u2)
    if cfg[C_HOLD] > 0.0 and (cfg[C_ALIGN] <= 0.0 or abs(th2) <= lim):
        u1, u2 = holding_inputs(cfg, f, d1, d2, u1, u2)
    if cfg[C_RELEASE] > 0.0:
        note_alignment(cfg, cs, th2)
    return friction_compensated(cfg, xd, th1d, u1, u2)


@njit(**FAST)
def note_alignment(cfg, cs, th2):
    """Keep the hysteresis of the locked catch's push in cs[S_ALIGNING]: begun beyond
    lock_align, over once link 2 is back within lock_release (a push that ends at lock_align
    chatters there while the joint creeps out, and link 1 drifts off with it). Asked only
    while lock_release > 0; the push's limit is then lock_release while S_ALIGNING is 1."""
    a = abs(th2)
    if a > cfg[C_ALIGN]:
        cs[S_ALIGNING] = 1.0
    elif a < cfg[C_RELEASE]:
        cs[S_ALIGNING] = 0.0


@njit(**INLINE)
def _balance_inputs(p, cfg, K, cs, y):
    """The balance's inputs: the LQR (Sec. V step 4), or the locked plant's while link 2 sticks
    near upright (``SwingUpConfig.lock_angle``), plus the known friction."""
    x, xd, th1, th1d, th2, th2d = y
    # a joint known to stick (gating on its weight's torque below c: 17 of 40, not 25); the
    # settings first, so that the balance of a run without the lock wraps no angle per sample
    if (FRICTION_LAWS and cfg[C_LOCK_ANGLE] > 0.0 and cfg[C_FC_2] > 0.0
            and abs(th2d) < cfg[C_LOCK_RATE]):
        d = ph.wrap_angle(th2)
        if abs(d) < cfg[C_LOCK_ANGLE]:
            # the same law as slip_aware_inputs with lock_release = lock_hold = 0, kept as it
            # was so that the locked set's runs stay bit for bit (numba contracts the
            # arithmetic of a changed body differently, and the runs are chaotic)
            if cfg[C_RELEASE] > 0.0 or cfg[C_HOLD] > 0.0:
                return slip_aware_inputs(p, cfg, cs, y, d)
            u1, u2 = locked_inputs(cfg, x, xd, th1, th1d, th2)
            if cfg[C_ALIGN] > 0.0:
                f, d1, d2 = locked_friction(p, x, xd, th1, th1d, th2, u1, u2)
                u1, u2 = aligning_inputs(cfg, cfg[C_ALIGN], d, th2d, f, d1, d2, u1, u2)
            return friction_compensated(cfg, xd, th1d, u1, u2)
    u1, u2 = lqr_inputs(K, x, xd, th1, th1d, th2, th2d)
    return friction_compensated(cfg, xd, th1d, u1, u2)


@njit(**INLINE)
def _inputs(p, cfg, K, cs, mode, y):
    """The inputs of a mode's law (the LQR in balance; the approach; Case I, Case II), corrected
    over the sample, within the known limits, plus the known friction."""
    x, xd, th1, th1d, th2, th2d = y
    if mode == BALANCE:
        return _balance_inputs(p, cfg, K, cs, y)
    kind, gain = sv.law(cfg, mode, DRAIN_CCW)
    k2 = cfg[C_K2]
    if kind == sv.LAW_APPROACH:
        xdd, th1dd = approach_accelerations(cfg, cs[S_PHI_TARGET], x, xd, th1, th1d)
    elif kind == sv.LAW_CASE1:
        xdd, th1dd = case1_accelerations(p, gain, k2, x, xd, th1, th1d, th2, th2d)
        if FRICTION_LAWS and cfg[C_KICK] > 0.0 and abs(th2d) < KICK_RATE:
            th1dd = kicked_acceleration(p, cfg, x, xd, th1, th1d, th2, xdd, th1dd)
    else:  # HOLD, BRAKE, COAST: Case II
        xdd, th1dd = -k2 * xd, -gain * th1d
    u1, u2, _ = ph.actuated_inputs(p, x, xd, th1, th1d, th2, th2d, xdd, th1dd)
    if cfg[C_ZOH] > 0.5 and mode != APPROACH:  # the approach is our own law: sampled as is
        u1, u2 = zoh_corrected_inputs(p, cfg[C_DT], x, xd, th1, th1d, th2, th2d, xdd, th1dd,
                                      u1, u2)
    u1, u2 = limited_inputs(p, cfg, x, xd, th1, th1d, th2, th2d, xdd, th1dd, u1, u2)
    return friction_compensated(cfg, xd, th1d, u1, u2)


@njit(**FAST)
def kicked_acceleration(p, cfg, x, xd, th1, th1d, th2, xdd, th1dd):
    """Case I's θ̈1, raised (same sign) until the joint-2 torque a stuck link 2 would need
    under (ẍ, θ̈1) — the passive row of (1) with θ̈2 = θ̇2 = 0: a13·ẍ + a23·θ̈1 + b3 + g3 — is
    drive_kick·c (c the known Coulomb level): beyond what the joint holds, so link 2 breaks
    loose. Without it a link 2 stuck near hanging turns with link 1 as one body (there a23 ≈ 0:
    slow drives ask the joint for almost nothing) and the drive pumps nothing into it. Within
    ±KICK_ACC; a drive that already asks for more is kept."""
    tr = ph.trig(th1, th2)
    _, _, a13, _, a23, _ = ph.mass_entries_trig(p, tr)
    _, _, b3 = ph.bias_entries_trig(p, tr, th1d, 0.0)
    _, g3 = ph.gravity_entries_trig(p, tr)
    tau = a13 * xdd + a23 * th1dd + b3 + g3
    fk = cfg[C_KICK] * cfg[C_FC_2]
    if abs(tau) >= fk or a23 == 0.0:
        return th1dd
    s = 1.0 if a23 * th1dd >= 0.0 else -1.0   # the raise goes the drive's way
    return max(-KICK_ACC, min(KICK_ACC, th1dd + (s * fk - tau) / a23))


@njit(**FAST)
def supervisor_step(p, cfg, K, P, cs, t, x, xd, th1, th1d, th2, th2d):
    """One sample of the swing-up supervisor (Sec. V) → (u1, u2); the mode is left in cs[S_MODE].

    ``p`` are the parameters the controller believes (its model), ``cfg`` the configuration
    array, ``K``/``P`` the LQR gain and cost matrices, ``cs`` the controller state (mutated).
    The same as :func:`supervisor` with the measurement as six floats.
    """
    return supervisor(t, (x, xd, th1, th1d, th2, th2d), cs, p, cfg, K, P)


@njit(**FAST)
def supervisor(t, y, cs, p, cfg, K, P):
    """:func:`supervisor_step` in the compiled-controller form ``step(t, y, mem, *ctx) -> u``
    (``y`` the measured state as a tuple; ``ctx`` = (p, cfg, K, P)): the kernel the closed loop
    of :mod:`dipc.loop` calls every sample. A balance that keeps the pendulum (V ≤ the lost
    level) is the LQR alone, first: most samples of a run are those."""
    x, xd, th1, th1d, th2, th2d = y
    if int(cs[S_MODE]) == BALANCE and cost_to_go(P, x, xd, th1, th1d, th2, th2d) <= cfg[C_V_LOST]:
        return _balance_inputs(p, cfg, K, cs, y)
    return _sample(t, y, cs, p, cfg, K, P)


@njit(**INLINE)
def _sample(t, y, cs, p, cfg, K, P):
    """Any other sample: the mode switch (at most one per sample: every mode entered is on
    record for at least one sample), then the mode's inputs."""
    phi = ph.wrap_angle(y[2] - HALF_PI)
    mode = int(cs[S_MODE])
    if mode == INIT:
        mode = _first_mode(cfg, P, cs, t, phi, y)
    new = _next_mode(p, cfg, P, cs, t, mode, phi, y)
    if new != mode:
        _enter(cs, new, t)
        mode = new
    return _inputs(p, cfg, K, cs, mode, y)


@njit(**FAST)
def friction_compensated(cfg, xd, th1d, u1, u2):
    """The inputs plus the friction the controller knows (``SwingUpConfig.friction_cart``,
    ``friction_joint1``: Coulomb and viscous, :func:`dipc._physics.friction` of the measured
    velocities), within the actuator limits: the model's laws then act on the plant as on the
    frictionless model. Zero friction known: the inputs as they are."""
    u1 = u1 + ph.friction(cfg[C_FC_X], cfg[C_FV_X], xd)
    u2 = u2 + ph.friction(cfg[C_FC_1], cfg[C_FV_1], th1d)
    return _clip(u1, cfg[C_U1_MAX]), _clip(u2, cfg[C_U2_MAX])


@njit(**FAST)
def zoh_corrected_inputs(p, dt, x, xd, th1, th1d, th2, th2d, xdd, th1dd, u1, u2):
    """Inputs to hold for one sample ``dt`` so that the model ends it with the velocities the
    prescribed accelerations give: ẋ + xdd·dt and θ̇1 + th1dd·dt.

    (u1, u2) realize (xdd, th1dd) at the sample instant (the inverse dynamics); held for a
    sample they realize them only there, because link 2 keeps moving and the inputs it takes
    change. One Newton step on the model's RK4 prediction of the sample corrects that, with the
    Jacobian dt·[[a¹¹, a¹²], [a¹², a²²]] of the end velocities in the inputs (A⁻¹, (25));
    positive definite, so the step always exists. At 1 kHz this keeps E2 within 5e-7 J while
    link 1 is held, where the inputs of the instant leak 4e-5 J (docs/decisions.md).
    """
    _, xd_end, _, th1d_end, _, _ = ph.rk4_step(ph.param_tuple(p), x, xd, th1, th1d, th2, th2d,
                                                u1, u2, dt)
    r1 = xd_end - (xd + xdd * dt)
    r2 = th1d_end - (th1d + th1dd * dt)
    i11, i12, _, i22, _, _, _, _ = _inverse_entries(p, x, xd, th1, th1d, th2, th2d)
    det = (i11 * i22 - i12 * i12) * dt
    return u1 - (i22 * r1 - i12 * r2) / det, u2 - (i11 * r2 - i12 * r1) / det
