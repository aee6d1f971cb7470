"""The general impulse–momentum swing-up (docs/generalization.md) as compiled kernels.

A chain whose last joint is passive: the pumping link k (the last actuated link) makes
rest-to-rest maneuvers inside φ = ψ − π/2 ∈ [−α, α] (ψ its absolute angle), every other actuated
coordinate is held by inverse dynamics, and the passive link n gains energy. The plant is asked
for everything: M and h (``mass_bias``), the energies (``energy``), one RK4 step (``rk4_step``).
The generic part (:func:`core`) works on M, h and the energies the per-plant step gives it;
the per-plant step faces the closed loop binds are rendered from ``_impulse_face.py`` for each
plant (:func:`dipc.controllers.impulse.step_face`: a kernel taking another kernel as an
argument is never served from numba's cache).

The mode logic is the paper's supervisor's, written once in :mod:`dipc.controllers._supervisor`
(modes :data:`MODE_NAMES`) without its balance, which the generic LQR does through
:class:`~dipc.controllers.switch.Switch`; this module evaluates the chain's laws.
"""

import math

import numpy as np

from dipc._util.jit import njit
from dipc._util.scalar import FAST, INLINE, wrap_angle
from dipc.controllers import _supervisor as sv
from dipc.controllers._friction_budget import coast_loss
from dipc.controllers._supervisor import (  # the shared slots of both layouts
    APPROACH,
    BRAKE,
    C_A1_MAX,
    C_DT,
    C_K2,
    C_TOP_MARGIN,
    C_W1,
    C_ZOH,
    COAST,
    HOLD,
    INIT,
    S_MODE,
    S_PHI_TARGET,
    S_RETARGET,
)

HALF_PI = 0.5 * math.pi

DRAIN_CCW, DRAIN_CW = 6, 7
MODE_NAMES = sv.MODE_NAMES + ("drain_ccw", "drain_cw")

# ---- configuration (block "cfg"): the shared block, the chain's own slots, prepare's blocks --
(C_NQ, C_K, C_N, C_TH0, C_LK, C_DN, C_MN, C_G, C_ET_UP, C_W_HOLD, C_A_HOLD_MAX, C_HOLD_TOL,
 C_HOLDD_TOL, C_NS, C_NI, C_NP, C_SLEW, C_U0_MAX, C_U1_MAX, C_U2_MAX,
 C_RATE_FILTER, C_FC_N, C_FV_N, C_PROFILE, C_PROFILE_T, C_RESWING_PROFILE) = range(sv.N_CFG,
                                                                          sv.N_CFG + 26)
N_CFG = sv.N_CFG + 26
#: the maneuvers' profiles (``profile``): the paper's Case I then a brake, or a rest-to-rest
#: motion of the pumping link with a smooth acceleration (:func:`profile_point`)
PROFILES = ("step", "quintic", "cycloid")
P_STEP, P_QUINTIC, P_CYCLOID = range(3)

# ---- memory: the shared slots, then the chain's own -----------------------------------------
S_EN, S_ULAST = sv.N_MEM, sv.N_MEM + 1
S_ULAST_N = 3       # S_ULAST … S_ULAST + 2: the last inputs (the slew limit), then S_HAVE_U
S_HAVE_U = S_ULAST + S_ULAST_N
S_YF = S_HAVE_U + 1  # S_YF … S_YF + 7: the filtered measurement (rate_filter), then S_HAVE_YF
S_HAVE_YF = S_YF + 8
# a shaped maneuver's start and end angle φ (rad); the profile of this swing-up: ``profile``
# from the run's start, else ``reswing_profile`` (a swing-up after a lost catch)
S_PHI0, S_PHI1, S_PROFILE, N_MEM = range(S_HAVE_YF + 1, S_HAVE_YF + 5)


@njit(**FAST)
def prepare(c):
    """(p, p0, cfg, roles, catch, work) from the packed array
    [cfg (N_CFG) | p (np) | p0 (np) | hold (nq) | act (nq) | P (ns·ns) | target (ns) | angle (ns)].
    ``p0`` is the model with the passive link's m_n = I_n = 0 (its energy: G5); ``roles`` =
    (hold, act): the held coordinates' targets, 1 for the actuated coordinates; ``catch`` =
    (P, target, angle) of the catch's cost-to-go; ``work`` = (M, h, acc, u, ys), scratch."""
    cfg = c[0:N_CFG]
    nq, ns, npar = int(cfg[C_NQ]), int(cfg[C_NS]), int(cfg[C_NP])
    a = N_CFG
    p = c[a:a + npar]
    a += npar
    p0 = c[a:a + npar]
    a += npar
    hold = c[a:a + nq]
    a += nq
    act = c[a:a + nq]
    a += nq
    pm = c[a:a + ns * ns].reshape((ns, ns))
    a += ns * ns
    tgt = c[a:a + ns]
    ang = c[a + ns:a + 2 * ns]
    work = (np.empty((nq, nq)), np.empty(nq), np.empty(nq), np.empty(int(cfg[C_NI])), np.empty(ns))
    return p, p0, cfg, (hold, act), (pm, tgt, ang), work


@njit(**FAST)
def reset(mem, p, p0, cfg, roles, catch, work):
    sv.reset_memory(cfg, mem)
    mem[S_EN] = math.nan


# ---- the generic part: M, h given ---------------------------------------------------------------

@njit(**FAST)
def fill(mb, M, hv):
    """M (full, symmetric) and h from the plant's ``mass_bias`` (upper triangle row by row, h)."""
    up, hh = mb
    nq = hv.shape[0]
    i0 = 0
    for i in range(nq):
        for j in range(i, nq):
            M[i, j] = up[i0]
            M[j, i] = up[i0]
            i0 += 1
        hv[i] = hh[i]


@njit(**FAST)
def psi_of(cfg, y):
    """(ψ, ψ̇): the pumping link's absolute angle and rate (θ1 + … + θk)."""
    k, th0 = int(cfg[C_K]), int(cfg[C_TH0])
    a, r = 0.0, 0.0
    for j in range(th0, k + 1):
        a += y[2 * j]
        r += y[2 * j + 1]
    return a, r


@njit(**FAST)
def passive_acc(M, hv, acc, n):
    """The passive coordinate's acceleration from its row of M·q̈ + h = B·u (no input there)."""
    s = hv[n]
    for j in range(hv.shape[0]):
        if j != n:
            s += M[n, j] * acc[j]
    acc[n] = -s / M[n, n]


@njit(**FAST)
def _held_acc(cfg, y, act, acc, gain_hold):
    """The held coordinates brake: q̈_j = −k2·q̇_j (23); returns Σ of the held angles' q̈ below k."""
    k, th0, n = int(cfg[C_K]), int(cfg[C_TH0]), int(cfg[C_N])
    c0 = 0.0
    for j in range(n + 1):
        if j != k and j != n and act[j] > 0.5:
            acc[j] = -gain_hold * y[2 * j + 1]
            if j >= th0:
                c0 += acc[j]
    return c0


@njit(**FAST)
def case1_acc(cfg, y, M, hv, act, acc, k1):
    """Case I: held coordinates by (23), the pumping link by the constraint (21) (G3), the
    passive link by its row; returns ψ̈. (21) is linear in the pumping coordinate's q̈_k:
    solved from its values at q̈_k = 0 and 1 (the passive row eliminated each time)."""
    k, n = int(cfg[C_K]), int(cfg[C_N])
    c0 = _held_acc(cfg, y, act, acc, cfg[C_K2])
    psi, _ = psi_of(cfg, y)
    beta = y[2 * n]
    w = 0.0
    for j in range(int(cfg[C_TH0]), n + 1):
        w += y[2 * j + 1]
    cb, sb = math.cos(beta), math.sin(beta)
    lk, dn, g = cfg[C_LK], cfg[C_DN], cfg[C_G]
    rest = -dn * w * w * sb + g * math.cos(psi)
    acc[k] = 0.0
    passive_acc(M, hv, acc, n)
    f0 = dn * cb * (c0 + acc[n]) + rest - k1 * lk * c0
    acc[k] = 1.0
    passive_acc(M, hv, acc, n)
    f1 = dn * cb * (c0 + 1.0 + acc[n]) + rest - k1 * lk * (c0 + 1.0)
    acc[k] = -f0 / (f1 - f0)
    passive_acc(M, hv, acc, n)
    return c0 + acc[k]


@njit(**FAST)
def case2_acc(cfg, y, M, hv, act, acc, k3):
    """Case II: held coordinates by (23), the pumping link braked, ψ̈ = −k3·ψ̇ (31)."""
    k, n = int(cfg[C_K]), int(cfg[C_N])
    c0 = _held_acc(cfg, y, act, acc, cfg[C_K2])
    _, psid = psi_of(cfg, y)
    acc[k] = -k3 * psid - c0
    passive_acc(M, hv, acc, n)


_clip = sv.clip


@njit(**FAST)
def profile_point(shape, tau):
    """(s, s', s'') of a rest-to-rest profile at τ ∈ [0, 1] (clamped): the fraction of the
    displacement made, and its first two derivatives in τ. ``quintic``: the minimum-jerk
    s = 10τ³ − 15τ⁴ + 6τ⁵; ``cycloid``: the cosine-shaped acceleration s = τ − sin(2πτ)/(2π).
    Both start and end at rest with zero acceleration, so the torque has no step."""
    t = min(max(tau, 0.0), 1.0)
    if shape == P_QUINTIC:
        return (t * t * t * (10.0 - 15.0 * t + 6.0 * t * t),
                30.0 * t * t * (1.0 - t) * (1.0 - t),
                60.0 * t * (1.0 - t) * (1.0 - 2.0 * t))
    w = 2.0 * math.pi
    return t - math.sin(w * t) / w, 1.0 - math.cos(w * t), w * math.sin(w * t)


@njit(**FAST)
def shaped_acc(cfg, mem, t, y, M, hv, act, acc):
    """A shaped maneuver: held coordinates by (23), the pumping link along its rest-to-rest
    profile from φ0 to φ1 in ``profile_time`` (the reference's acceleration, and a critically
    damped correction at the approach's w1 toward the reference), the passive link by its row."""
    k, n = int(cfg[C_K]), int(cfg[C_N])
    c0 = _held_acc(cfg, y, act, acc, cfg[C_K2])
    big_t = cfg[C_PROFILE_T]
    s, ds, dds = profile_point(int(mem[S_PROFILE]), (t - mem[sv.S_T_MODE]) / big_t)
    span = mem[S_PHI1] - mem[S_PHI0]
    psi, psid = psi_of(cfg, y)
    e = wrap_angle(HALF_PI + mem[S_PHI0] + span * s - psi)
    w1 = cfg[C_W1]
    a = span * dds / (big_t * big_t) + w1 * w1 * e + 2.0 * w1 * (span * ds / big_t - psid)
    acc[k] = a - c0
    passive_acc(M, hv, acc, n)


@njit(**FAST)
def approach_acc(cfg, y, hold, M, hv, act, acc, phi_target):
    """Step 2 of Sec. V, general: every held coordinate to its hold target and the pumping link
    to rest at ψ = π/2 + phi_target, each critically damped (clipped), the rest by the model."""
    k, th0, n = int(cfg[C_K]), int(cfg[C_TH0]), int(cfg[C_N])
    wh, w1 = cfg[C_W_HOLD], cfg[C_W1]
    c0 = 0.0
    for j in range(n + 1):
        if j != k and j != n and act[j] > 0.5:
            e = y[2 * j] - hold[j]
            if j >= th0:
                e = wrap_angle(e)
            acc[j] = _clip(-wh * wh * e - 2.0 * wh * y[2 * j + 1], cfg[C_A_HOLD_MAX])
            if j >= th0:
                c0 += acc[j]
    psi, psid = psi_of(cfg, y)
    e1 = wrap_angle(psi - HALF_PI - phi_target)
    acc[k] = _clip(-w1 * w1 * e1 - 2.0 * w1 * psid, cfg[C_A1_MAX]) - c0
    passive_acc(M, hv, acc, n)


@njit(**FAST)
def inputs_of(M, hv, act, acc, u):
    """u: the actuated rows of M·q̈ + h (the plant's inverse dynamics)."""
    i = 0
    for j in range(hv.shape[0]):
        if act[j] > 0.5:
            s = hv[j]
            for m in range(hv.shape[0]):
                s += M[j, m] * acc[m]
            u[i] = s
            i += 1


@njit(**FAST)
def zoh_fix(cfg, y, s1, M, act, acc, u):
    """One Newton step so that the held inputs give, after one sample, the actuated velocities the
    prescribed accelerations give (as the paper's ``albahkali._core.zoh_corrected_inputs``): the end
    velocities' Jacobian in u is dt·(M⁻¹)_AA, whose inverse is the Schur complement
    M̄ = M_AA − M_An·M_nA/M_nn."""
    n, dt = int(cfg[C_N]), cfg[C_DT]
    nq = acc.shape[0]
    ia = 0
    for i in range(nq):
        if act[i] < 0.5:
            continue
        du = 0.0
        for j in range(nq):
            if act[j] < 0.5:
                continue
            r = s1[2 * j + 1] - (y[2 * j + 1] + acc[j] * dt)
            mbar = M[i, j] - M[i, n] * M[n, j] / M[n, n]
            du -= mbar * r / dt
        u[ia] += du
        ia += 1


@njit(**FAST)
def stopped_state(cfg, y, M, ys):
    """The state right after an impulsive stop of the pumping link (ψ̇ → 0, held rates kept): the
    passive coordinate's momentum Σ_j M_nj·q̇_j does not jump (G4, (17))."""
    k, n = int(cfg[C_K]), int(cfg[C_N])
    for j in range(ys.shape[0]):
        ys[j] = y[j]
    _, psid = psi_of(cfg, y)
    dk = -psid                       # the jump of q̇_k that makes ψ̇ = 0
    ys[2 * k + 1] = y[2 * k + 1] + dk
    ys[2 * n + 1] = y[2 * n + 1] - M[n, k] * dk / M[n, n]


@njit(**FAST)
def cost_to_go(y, pm, tgt, ang, ys, stopped_top):
    """V(e) = eᵀ·P·e of the catch (angles wrapped); of ``ys``, not ``y``, if ``stopped_top``."""
    nn = tgt.shape[0]
    v = 0.0
    for i in range(nn):
        ei = (ys[i] if stopped_top else y[i]) - tgt[i]
        if ang[i] > 0.5:
            ei = wrap_angle(ei)
        row = 0.0
        for j in range(nn):
            ej = (ys[j] if stopped_top else y[j]) - tgt[j]
            if ang[j] > 0.5:
                ej = wrap_angle(ej)
            row += pm[i, j] * ej
        v += ei * row
    return v


@njit(**FAST)
def energy_target(cfg, mem, phi):
    """E_nT: the paper's E2T (the top over link k upright) until a coast missed; then the top over
    link k held at φ (G5: E_nT(ψ) = m_n·g·(Y_O + l_k·sin ψ + d_n)) plus ``top_margin``."""
    if mem[S_RETARGET] < 0.5:
        return cfg[C_ET_UP]
    return cfg[C_ET_UP] - cfg[C_MN] * cfg[C_G] * cfg[C_LK] * (1.0 - math.cos(phi)) \
        + cfg[C_TOP_MARGIN]


@njit(**FAST)
def _friction_loss(cfg, M, psi_n, w_n):
    """The energy the passive joint's known friction takes over the coast to the top, link n
    at absolute angle ``psi_n`` turning at ``w_n`` about its joint (J = M_nn; the friction
    budget of :mod:`dipc.controllers._friction_budget`); 0 when no friction is known."""
    n = int(cfg[C_N])
    return coast_loss(cfg[C_FC_N], cfg[C_FV_N], M[n, n], cfg[C_MN] * cfg[C_G] * cfg[C_DN],
                      psi_n, w_n)


@njit(**FAST)
def _held_ok(cfg, y, hold, act):
    """Every held coordinate at its target and at rest (within hold_tol, holdd_tol)."""
    k, th0, n = int(cfg[C_K]), int(cfg[C_TH0]), int(cfg[C_N])
    for j in range(n + 1):
        if j != k and j != n and act[j] > 0.5:
            e = y[2 * j] - hold[j]
            if j >= th0:
                e = wrap_angle(e)
            if abs(e) >= cfg[C_HOLD_TOL] or abs(y[2 * j + 1]) >= cfg[C_HOLDD_TOL]:
                return False
    return True


@njit(**INLINE)
def _coast_missed(cfg, mem, t, y, psid):
    """In COAST: has the passive link passed its top, or turned back, without being caught?"""
    n = int(cfg[C_N])
    psi, _ = psi_of(cfg, y)
    top = wrap_angle(psi + y[2 * n] - HALF_PI)   # the passive link's angle from upright
    return sv.coast_missed(cfg, mem, t, top, psid + y[2 * n + 1], psid)


@njit(**INLINE)
def _top_value(cfg, y, catch, ys):
    """V of the catch at the passive link's top over link k held here, at rest (``ys`` scratch)."""
    n = int(cfg[C_N])
    psi, _ = psi_of(cfg, y)
    for j in range(ys.shape[0]):
        ys[j] = y[j] if j % 2 == 0 else 0.0
    ys[2 * n] = HALF_PI - psi
    pm, tgt, ang = catch
    return cost_to_go(y, pm, tgt, ang, ys, True)


@njit(**INLINE)
def _hold_next(t, y, mem, cfg, roles, catch, work, en, phi):
    """From HOLD: drive, drain, coast, approach or stay (shared rules on E_n, Case I, the catch)."""
    n = int(cfg[C_N])
    psi, psid = psi_of(cfg, y)
    target = energy_target(cfg, mem, phi) + _friction_loss(cfg, work[0], psi + y[2 * n],
                                                           psid + y[2 * n + 1])
    k1, base = sv.rest_gain(cfg, mem, en, target, DRAIN_CCW)
    if base != COAST:
        M, hv, acc, _, _ = work
        a1 = case1_acc(cfg, y, M, hv, roles[1], acc, k1)
        return sv.rest_start(cfg, mem, t, phi, a1, base)
    return sv.coast_or_upright(cfg, mem, _top_value(cfg, y, catch, work[4]))


@njit(**INLINE)
def _pump_next(t, y, mem, cfg, act, work, mode, en_stop, phi, psid):
    """In a maneuver: the shared rule on E_n after an impulsive stop (G4), the stop point and the
    energy target there; Case I is evaluated only when the rule asks whether |ψ̇| peaked."""
    stop_at = phi + sv.stop_distance(cfg, psid)
    n = int(cfg[C_N])
    psi, _ = psi_of(cfg, y)
    # the passive link's rate after the stop: the stopped state (work's ys, on entry)
    target = energy_target(cfg, mem, stop_at) + _friction_loss(cfg, work[0], psi + y[2 * n],
                                                               work[4][2 * n + 1])
    new = sv.pump_next(cfg, mem, t, mode, en_stop, target, stop_at, psid, DRAIN_CCW)
    if new == sv.PEAK:
        M, hv, acc, _, _ = work
        a1 = case1_acc(cfg, y, M, hv, act, acc, sv.gain_of(cfg, mode, DRAIN_CCW))
        new = sv.peak_next(mode, a1, psid)
    return new


@njit(**INLINE)
def next_mode(t, y, mem, cfg, roles, catch, work, en, en_stop):
    """The mode after this sample (entered): sv's rules on the chain's pumping and passive links."""
    hold, act = roles
    psi, psid = psi_of(cfg, y)
    phi = wrap_angle(psi - HALF_PI)
    mode = int(mem[S_MODE])
    if mode == INIT:
        mem[S_PROFILE] = cfg[C_PROFILE] if t < 0.5 * cfg[C_DT] else cfg[C_RESWING_PROFILE]
        mode = sv.first_mode(cfg, mem, t, _held_ok(cfg, y, hold, act), psid, phi, DRAIN_CCW)
    if mode == APPROACH:
        new = sv.approach_next(cfg, mem, _held_ok(cfg, y, hold, act), phi, psid)
    elif mode == HOLD:
        new = _hold_next(t, y, mem, cfg, roles, catch, work, en, phi)
    elif mode == BRAKE:
        new = sv.brake_next(cfg, mem, t, psid)
    elif mode == COAST:
        new = sv.after_coast(mem, _coast_missed(cfg, mem, t, y, psid))
        if new == HOLD:  # missed: pump again with the re-swing's profile
            mem[S_PROFILE] = cfg[C_RESWING_PROFILE]
    elif mem[S_PROFILE] > 0.5:  # a shaped maneuver runs its profile to its end, at rest
        new = HOLD if t - mem[sv.S_T_MODE] >= cfg[C_PROFILE_T] - 0.5 * cfg[C_DT] else mode
    else:  # DRIVE_* or DRAIN_*
        new = _pump_next(t, y, mem, cfg, act, work, mode, en_stop, phi, psid)
    if new != mode:
        sv.enter(mem, new, t, DRAIN_CCW)
        if mem[S_PROFILE] > 0.5 and (new == sv.DRIVE_CCW or new == sv.DRIVE_CW
                                     or new == DRAIN_CCW or new == DRAIN_CW):
            # from here to the interval's edge in the maneuver's direction
            mem[S_PHI0] = phi
            mem[S_PHI1] = cfg[sv.C_ALPHA] if (new == sv.DRIVE_CCW or new == DRAIN_CCW) \
                else -cfg[sv.C_ALPHA]
    return new


@njit(**FAST)
def core(t, y, mem, cfg, roles, catch, work, en, en_stop):
    """One sample of the general swing-up (Sec. V, generalized): the mode switch, then the
    inputs in ``work``'s u. ``en`` is E_n now, ``en_stop`` E_n after an impulsive stop (G4);
    ``work``'s ys holds the stopped state on entry (used as scratch). Returns True when the
    caller should apply the ZOH correction (:func:`zoh_fix`)."""
    mem[S_EN] = en
    mode = next_mode(t, y, mem, cfg, roles, catch, work, en, en_stop)
    hold, act = roles
    M, hv, acc, u, _ = work
    kind, gain = sv.law(cfg, mode, DRAIN_CCW)
    if kind == sv.LAW_APPROACH:
        approach_acc(cfg, y, hold, M, hv, act, acc, mem[S_PHI_TARGET])
    elif kind == sv.LAW_CASE1 and mem[S_PROFILE] > 0.5:
        shaped_acc(cfg, mem, t, y, M, hv, act, acc)
    elif kind == sv.LAW_CASE1:
        case1_acc(cfg, y, M, hv, act, acc, gain)
    else:  # HOLD, BRAKE, COAST: Case II
        case2_acc(cfg, y, M, hv, act, acc, gain)
    inputs_of(M, hv, act, acc, u)
    return cfg[C_ZOH] > 0.5 and mode != APPROACH


@njit(**FAST)
def limit_inputs(cfg, M, hv, act, acc, u):
    """Inputs within the limits the controller knows (``u_max``), keeping the most important
    law, as the paper's supervisor does (``albahkali._core.limited_inputs``): when the pumping
    link's input would exceed its limit it is clipped and the held inputs are solved again so
    that the held coordinates still follow their laws (held first); a held input that then
    exceeds its limit is clipped and the pumping input solved again for its law. The inputs'
    effect on the accelerations is (M⁻¹)_AA, the free accelerations −M⁻¹·h."""
    ni = u.shape[0]
    over = False
    for i in range(ni):
        if abs(u[i]) > cfg[C_U0_MAX + i]:
            over = True
    if not over:
        return
    if ni == 1:
        u[0] = _clip(u[0], cfg[C_U0_MAX])
        return
    nq = hv.shape[0]
    mi = np.linalg.inv(M)
    idx = np.empty(ni, dtype=np.int64)   # the coordinate each input drives
    j = 0
    for q in range(nq):
        if act[q] > 0.5:
            idx[j] = q
            j += 1
    c = np.empty(ni)                     # the actuated coordinates' free accelerations
    for a in range(ni):
        v = 0.0
        for q in range(nq):
            v -= mi[idx[a], q] * hv[q]
        c[a] = v
    ip = ni - 1                          # the pumping link's input: the last one
    lim = cfg[C_U0_MAX + ip]
    if abs(u[ip]) > lim:
        u[ip] = _clip(u[ip], lim)
        nh = ni - 1
        g = np.empty((nh, nh))
        r = np.empty(nh)
        for a in range(nh):
            r[a] = acc[idx[a]] - c[a] - mi[idx[a], idx[ip]] * u[ip]
            for b in range(nh):
                g[a, b] = mi[idx[a], idx[b]]
        uh = np.linalg.solve(g, r)
        for a in range(nh):
            u[a] = uh[a]
    held_over = False
    for a in range(ni - 1):
        if abs(u[a]) > cfg[C_U0_MAX + a]:
            u[a] = _clip(u[a], cfg[C_U0_MAX + a])
            held_over = True
    if held_over:
        v = acc[idx[ip]] - c[ip]
        for a in range(ni - 1):
            v -= mi[idx[ip], idx[a]] * u[a]
        u[ip] = v / mi[idx[ip], idx[ip]]
    u[ip] = _clip(u[ip], lim)


@njit(**FAST)
def shape_inputs(cfg, mem, u):
    """The inputs within the limits the controller knows (``u_max``, clipped) and, with
    ``slew`` > 0, changed by at most slew·dt per sample from the last ones (a smoothed impulse:
    the brake and the start of a maneuver ramp instead of jumping). Remembers them."""
    dt, slew = cfg[C_DT], cfg[C_SLEW]
    for i in range(u.shape[0]):
        v = _clip(u[i], cfg[C_U0_MAX + i])
        if slew > 0.0 and mem[S_HAVE_U] > 0.5:
            v = mem[S_ULAST + i] + _clip(v - mem[S_ULAST + i], slew * dt)
        u[i] = v
        mem[S_ULAST + i] = v
    mem[S_HAVE_U] = 1.0


@njit(**FAST)
def filter_rates(cfg, mem, y, ys):
    """``ys``: the measurement with its rates through a first-order low-pass of time constant
    ``rate_filter`` (discrete, one step per sample); the angles as measured."""
    dt, tau = cfg[C_DT], cfg[C_RATE_FILTER]
    a = dt / (tau + dt)
    for j in range(ys.shape[0]):
        v = y[j]
        if j % 2 == 1:
            if mem[S_HAVE_YF] > 0.5:
                v = mem[S_YF + j] + a * (v - mem[S_YF + j])
            mem[S_YF + j] = v
        ys[j] = v
    mem[S_HAVE_YF] = 1.0
