"""The general impulse–momentum swing-up (docs/generalization.md) as compiled kernels.

A chain whose last joint is passive: the pumping link k (the last actuated link) makes
rest-to-rest maneuvers inside φ = ψ − π/2 ∈ [−α, α] (ψ its absolute angle), every other actuated
coordinate is held by inverse dynamics, and the passive link n gains energy. The plant is asked
for everything: M and h (``mass_bias``), the energies (``energy``), one RK4 step (``rk4_step``).
The generic part (:func:`core`) works on M, h and the energies the per-plant step gives it;
``step_pendubot``, ``step_dipc`` and ``step_triple`` are the per-plant faces the closed loop
binds (a kernel taking another kernel as an argument is never served from numba's cache).

Modes (:data:`MODE_NAMES`) are the paper's supervisor's (``dipc._control_core``) without its
balance, which the generic LQR does through :class:`~dipc.controllers.switch.Switch`.

Configuration: ``LAYOUT``-free, a header of sizes then blocks (see :func:`prepare`); memory
slots ``S_*``.
"""

import math

import numpy as np

from dipc._jit import njit
from dipc._physics import FAST, wrap_angle
from dipc.controllers._friction_budget import coast_loss
from dipc.plants import _dipc_kernels as dipc_k
from dipc.plants.generated import dipc as dipc_gen
from dipc.plants.generated import pendubot as pendubot_k
from dipc.plants.generated import triple as triple_k

HALF_PI = 0.5 * math.pi

APPROACH, HOLD, DRIVE_CCW, DRIVE_CW, BRAKE, COAST, DRAIN_CCW, DRAIN_CW = range(8)
MODE_NAMES = ("approach", "hold", "drive_ccw", "drive_cw", "brake", "coast", "drain_ccw",
              "drain_cw")
INIT = -1

# ---- the scalar configuration (block "cfg") -------------------------------------------------
(C_NQ, C_K, C_N, C_TH0, C_LK, C_DN, C_MN, C_G, C_K1, C_K1_DRAIN, C_K2, C_K3, C_ALPHA, C_ET_UP,
 C_E_TOL, C_REST_TOL, C_A_MIN, C_MARGIN, C_T_STALL, C_T_COAST_MAX, C_DT, C_PHI_TARGET,
 C_PHI_TOL, C_TOP_MARGIN, C_V_CATCH, C_BRAKE_AT_PEAK, C_ZOH, C_W_HOLD, C_W1, C_A_HOLD_MAX,
 C_A1_MAX, C_HOLD_TOL, C_HOLDD_TOL, C_NS, C_NI, C_NP, C_BRAKE_DECEL, C_SLEW, C_U0_MAX, C_U1_MAX,
 C_U2_MAX, C_RATE_FILTER, C_FC_N, C_FV_N) = range(44)
N_CFG = 44

# ---- memory ---------------------------------------------------------------------------------
(S_MODE, S_T_MODE, S_MANEUVERS, S_DRAINS, S_T_PUMP_END, S_PHI_TARGET, S_RETARGET, S_PREV_PSI,
 S_PREV_W, S_COAST_READY, S_N_MISSED, S_EN, S_ULAST) = range(13)
S_ULAST_N = 3       # S_ULAST … S_ULAST + 2: the last inputs (the slew limit), then S_HAVE_U
S_HAVE_U = S_ULAST + S_ULAST_N
S_YF = S_HAVE_U + 1  # S_YF … S_YF + 7: the filtered measurement (rate_filter), then S_HAVE_YF
S_HAVE_YF = S_YF + 8
N_MEM = S_HAVE_YF + 1


@njit(**FAST)
def prepare(c):
    """(p, p0, cfg, hold, act, P, target, angle, M, h, acc, u, ys) from the packed array:
    [cfg (N_CFG) | p (np) | p0 (np) | hold (nq) | act (nq) | P (ns·ns) | target (ns) | angle (ns)].
    ``p0`` is the model with the passive link's m_n = I_n = 0 and its joint's rotor Ir_n = 0 (its energy: G5); ``hold`` the
    held coordinates' targets; ``act`` 1 for the actuated coordinates. The rest is scratch."""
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
    return (p, p0, cfg, hold, act, pm, tgt, ang, np.empty((nq, nq)), np.empty(nq),
            np.empty(nq), np.empty(int(cfg[C_NI])), np.empty(ns))


@njit(**FAST)
def reset(mem, p, p0, cfg, hold, act, pm, tgt, ang, M, hv, acc, u, ys):
    for i in range(mem.shape[0]):
        mem[i] = 0.0
    mem[S_MODE] = INIT
    mem[S_T_PUMP_END] = math.nan
    mem[S_PHI_TARGET] = cfg[C_PHI_TARGET]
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


@njit(**FAST)
def _clip(v, lim):
    if v > lim:
        return lim
    if v < -lim:
        return -lim
    return v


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
    prescribed accelerations give (as ``dipc._control_core.zoh_corrected_inputs``): the end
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
    """V(e) = eᵀ·P·e of the catch (angles wrapped); ``stopped_top`` evaluates it at the state
    ``ys`` instead."""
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
def _sign(v):
    return 1.0 if v >= 0.0 else -1.0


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


@njit(**FAST)
def _enter(mem, new, t):
    if new == DRIVE_CCW or new == DRIVE_CW:
        mem[S_MANEUVERS] += 1.0
    elif new == DRAIN_CCW or new == DRAIN_CW:
        mem[S_DRAINS] += 1.0
    elif new == COAST:
        mem[S_T_PUMP_END] = t
        mem[S_COAST_READY] = 0.0
    mem[S_MODE] = new
    mem[S_T_MODE] = t


@njit(**FAST)
def _stop_distance(cfg, psid):
    """How far link k turns while braking: ψ̇·(1/k3 + dt) (the paper's exponential brake), or
    ψ̇²/(2·brake_decel) when a known torque limit caps the deceleration (brake_decel > 0)."""
    d = psid * (1.0 / cfg[C_K3] + cfg[C_DT])
    if cfg[C_BRAKE_DECEL] > 0.0:
        d2 = 0.5 * psid * abs(psid) / cfg[C_BRAKE_DECEL] + psid * cfg[C_DT]
        if abs(d2) > abs(d):
            d = d2
    return d


@njit(**FAST)
def _coast_missed(cfg, mem, t, y, psid):
    n = int(cfg[C_N])
    psi, _ = psi_of(cfg, y)
    top = wrap_angle(psi + y[2 * n] - HALF_PI)   # the passive link's angle from upright
    w = psid + y[2 * n + 1]
    missed = False
    if abs(psid) < cfg[C_REST_TOL]:
        if mem[S_COAST_READY] > 0.5:
            crossed = top * mem[S_PREV_PSI] < 0.0 and abs(top) < 1.0
            turned = w * mem[S_PREV_W] < 0.0
            missed = crossed or turned
        mem[S_COAST_READY] = 1.0
    mem[S_PREV_PSI] = top
    mem[S_PREV_W] = w
    return missed or (t - mem[S_T_MODE] > cfg[C_T_COAST_MAX] and abs(psid) < cfg[C_REST_TOL])


@njit(**FAST)
def core(t, y, mem, cfg, hold, act, pm, tgt, ang, M, hv, acc, u, ys, en, en_stop):
    """One sample of the general swing-up (Sec. V, generalized): the mode switch, then the
    inputs in ``u``. ``en`` is E_n now, ``en_stop`` E_n after an impulsive stop (G4); ``ys`` holds
    the stopped state on entry (used as scratch). Returns True when the caller should apply the
    ZOH correction (:func:`zoh_fix`)."""
    n = int(cfg[C_N])
    psi, psid = psi_of(cfg, y)
    phi = wrap_angle(psi - HALF_PI)
    alpha, rest_tol = cfg[C_ALPHA], cfg[C_REST_TOL]
    mem[S_EN] = en
    mode = int(mem[S_MODE])
    if mode == INIT:
        if abs(psid) < rest_tol and _held_ok(cfg, y, hold, act) and abs(phi) <= alpha:
            mode = HOLD
        else:
            mode = APPROACH
            mem[S_PHI_TARGET] = cfg[C_PHI_TARGET]
        _enter(mem, mode, t)
    new = mode
    if mode == APPROACH:
        if (_held_ok(cfg, y, hold, act) and abs(psid) < rest_tol
                and abs(phi - mem[S_PHI_TARGET]) < cfg[C_PHI_TOL] and abs(phi) <= alpha):
            new = HOLD
    elif mode == HOLD:
        target = energy_target(cfg, mem, phi) + _friction_loss(cfg, M, psi + y[2 * n],
                                                               psid + y[2 * n + 1])
        etol = cfg[C_TOP_MARGIN] if mem[S_RETARGET] > 0.5 else cfg[C_E_TOL]
        k1, base = 0.0, -1
        if en < target - etol:
            k1, base = cfg[C_K1], DRIVE_CCW
        elif en > target + etol:
            k1, base = cfg[C_K1_DRAIN], DRAIN_CCW
        else:
            new = COAST
        if base >= 0:
            a1 = case1_acc(cfg, y, M, hv, act, acc, k1)
            direction = _sign(a1)
            room = alpha - direction * phi
            if abs(a1) >= cfg[C_A_MIN] and room > cfg[C_MARGIN]:
                new = base if direction > 0.0 else base + 1
            elif t - mem[S_T_MODE] > cfg[C_T_STALL]:
                mem[S_PHI_TARGET] = -_sign(phi) * abs(cfg[C_PHI_TARGET])
                new = APPROACH
        if new == COAST:
            # the passive link's top over link k held here, at rest: outside the catch region, a
            # coast misses again and again; bring link k upright first
            for j in range(ys.shape[0]):
                ys[j] = y[j] if j % 2 == 0 else 0.0
            ys[2 * n] = HALF_PI - psi
            if cost_to_go(y, pm, tgt, ang, ys, True) > cfg[C_V_CATCH]:
                mem[S_PHI_TARGET] = 0.0
                new = APPROACH
    elif mode == BRAKE:
        if abs(psid) < rest_tol or (t - mem[S_T_MODE] > 10.0 / cfg[C_K3] + 2.0 * cfg[C_DT]
                                    and abs(psid) < 20.0 * rest_tol):
            new = HOLD
    elif mode == COAST:
        if _coast_missed(cfg, mem, t, y, psid):
            new = HOLD
            mem[S_RETARGET] = 1.0
            mem[S_N_MISSED] += 1.0
    else:  # DRIVE_* or DRAIN_*
        drain = mode >= DRAIN_CCW
        direction = 1.0 if (mode == DRIVE_CCW or mode == DRAIN_CCW) else -1.0
        k1 = cfg[C_K1_DRAIN] if drain else cfg[C_K1]
        stop_at = phi + _stop_distance(cfg, psid)
        target = energy_target(cfg, mem, stop_at) + _friction_loss(cfg, M, psi + y[2 * n],
                                                                   ys[2 * n + 1])
        if (not drain and en_stop >= target) or (drain and en_stop <= target):
            new = COAST
        elif direction * stop_at >= alpha:
            new = BRAKE
        elif direction * psid > rest_tol:
            a1 = case1_acc(cfg, y, M, hv, act, acc, k1)
            if cfg[C_BRAKE_AT_PEAK] > 0.5 and a1 * psid < 0.0:
                new = BRAKE
        elif direction * psid < -rest_tol:
            new = BRAKE
        elif t - mem[S_T_MODE] > cfg[C_T_STALL]:
            new = BRAKE
    if new != mode:
        _enter(mem, new, t)
        mode = new
    if mode == APPROACH:
        approach_acc(cfg, y, hold, M, hv, act, acc, mem[S_PHI_TARGET])
    elif mode == DRIVE_CCW or mode == DRIVE_CW:
        case1_acc(cfg, y, M, hv, act, acc, cfg[C_K1])
    elif mode == DRAIN_CCW or mode == DRAIN_CW:
        case1_acc(cfg, y, M, hv, act, acc, cfg[C_K1_DRAIN])
    else:  # HOLD, BRAKE, COAST: Case II
        case2_acc(cfg, y, M, hv, act, acc, cfg[C_K3])
    inputs_of(M, hv, act, acc, u)
    return cfg[C_ZOH] > 0.5 and mode != APPROACH


@njit(**FAST)
def limit_inputs(cfg, M, hv, act, acc, u):
    """Inputs within the limits the controller knows (``u_max``), keeping the most important
    law, as the paper's supervisor does (``dipc._control_core.limited_inputs``): when the pumping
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


@njit(**FAST)
def _sum2(e):
    return e[0] + e[1]


# ---- the per-plant faces: the plant's kernels, then the generic part ----------------------------

@njit(**FAST)
def step_pendubot(t, y, mem, p, p0, cfg, hold, act, pm, tgt, ang, M, hv, acc, u, ys):
    """One sample on the pendubot (nothing held; link 1 pumps link 2)."""
    pt, p0t = pendubot_k.param_tuple(p), pendubot_k.param_tuple(p0)
    if cfg[C_RATE_FILTER] > 0.0:
        filter_rates(cfg, mem, y, ys)
        y = pendubot_k.state_tuple(ys)
    fill(pendubot_k.mass_bias(pt, y), M, hv)
    en = _sum2(pendubot_k.energy(pt, y)) - _sum2(pendubot_k.energy(p0t, y))
    stopped_state(cfg, y, M, ys)
    yst = pendubot_k.state_tuple(ys)
    en_stop = _sum2(pendubot_k.energy(pt, yst)) - _sum2(pendubot_k.energy(p0t, yst))
    if core(t, y, mem, cfg, hold, act, pm, tgt, ang, M, hv, acc, u, ys, en, en_stop):
        s1 = pendubot_k.rk4_step(pt, y, pendubot_k.input_tuple(u), cfg[C_DT])
        zoh_fix(cfg, y, s1, M, act, acc, u)
    limit_inputs(cfg, M, hv, act, acc, u)
    shape_inputs(cfg, mem, u)
    return (u[0],)


@njit(**FAST)
def step_dipc(t, y, mem, p, p0, cfg, hold, act, pm, tgt, ang, M, hv, acc, u, ys):
    """One sample on the DIPC (cart held; link 1 pumps link 2): M, h from the generated chain
    kernels (equal to the hand-tuned ones to 1e-12), energies and RK4 from the hand-tuned."""
    pt, p0t = dipc_k.param_tuple(p), dipc_k.param_tuple(p0)
    if cfg[C_RATE_FILTER] > 0.0:
        filter_rates(cfg, mem, y, ys)
        y = dipc_k.state_tuple(ys)
    fill(dipc_gen.mass_bias(pt, y), M, hv)
    en = _sum2(dipc_k.energy(pt, y)) - _sum2(dipc_k.energy(p0t, y))
    stopped_state(cfg, y, M, ys)
    yst = dipc_k.state_tuple(ys)
    en_stop = _sum2(dipc_k.energy(pt, yst)) - _sum2(dipc_k.energy(p0t, yst))
    if core(t, y, mem, cfg, hold, act, pm, tgt, ang, M, hv, acc, u, ys, en, en_stop):
        s1 = dipc_k.rk4_step(pt, y, dipc_k.input_tuple(u), cfg[C_DT])
        zoh_fix(cfg, y, s1, M, act, acc, u)
    limit_inputs(cfg, M, hv, act, acc, u)
    shape_inputs(cfg, mem, u)
    return (u[0], u[1])


@njit(**FAST)
def step_triple(t, y, mem, p, p0, cfg, hold, act, pm, tgt, ang, M, hv, acc, u, ys):
    """One sample on the triple pendulum (cart and link 1 held; link 2 pumps link 3)."""
    pt, p0t = triple_k.param_tuple(p), triple_k.param_tuple(p0)
    if cfg[C_RATE_FILTER] > 0.0:
        filter_rates(cfg, mem, y, ys)
        y = triple_k.state_tuple(ys)
    fill(triple_k.mass_bias(pt, y), M, hv)
    en = _sum2(triple_k.energy(pt, y)) - _sum2(triple_k.energy(p0t, y))
    stopped_state(cfg, y, M, ys)
    yst = triple_k.state_tuple(ys)
    en_stop = _sum2(triple_k.energy(pt, yst)) - _sum2(triple_k.energy(p0t, yst))
    if core(t, y, mem, cfg, hold, act, pm, tgt, ang, M, hv, acc, u, ys, en, en_stop):
        s1 = triple_k.rk4_step(pt, y, triple_k.input_tuple(u), cfg[C_DT])
        zoh_fix(cfg, y, s1, M, act, acc, u)
    limit_inputs(cfg, M, hv, act, acc, u)
    shape_inputs(cfg, mem, u)
    return (u[0], u[1], u[2])


@njit(**FAST)
def case1_law_pendubot(p, cfg, act, M, hv, acc, u, y, k1):
    """The Case I torque on the pendubot at y (for tests and the G3 integration)."""
    fill(pendubot_k.mass_bias(pendubot_k.param_tuple(p), y), M, hv)
    case1_acc(cfg, y, M, hv, act, acc, k1)
    inputs_of(M, hv, act, acc, u)
    return u[0]


@njit(**FAST)
def case1_law_triple(p, cfg, act, M, hv, acc, u, y, k1):
    """The Case I inputs on the triple at y (cart and link 1 by (23))."""
    fill(triple_k.mass_bias(triple_k.param_tuple(p), y), M, hv)
    case1_acc(cfg, y, M, hv, act, acc, k1)
    inputs_of(M, hv, act, acc, u)
    return (u[0], u[1], u[2])
