"""The swing-up supervisor's mode logic (Sec. V), written once for the paper's DIPC kernel
(:mod:`dipc.controllers.albahkali._core`) and the general impulse kernel (:mod:`._impulse_kernels`).

Both run the same state machine on the pumping link (the paper's link 1; link k of a chain)
and the passive link it pumps: ``approach`` → ``hold`` → ``drive_*`` / ``drain_*`` (Case I) →
``brake`` (Case II) → ``hold`` … → ``coast``. What a rule needs of the plant — the angle φ of
the pumping link from upright and its rate, the passive link's energy and its energy after a
stop, the Case I acceleration, the catch's cost-to-go of the top — the kernel computes from
its own model and passes in as numbers; the rules here decide. A kernel asks for the Case I
acceleration only where a rule needs it (:data:`PEAK`), so the paper's supervisor does no
more work per sample than before.

The two kernels number their modes alike up to ``coast`` (0 … 5); the paper's then has
``balance`` (6), so its drain maneuvers are 7, 8 and the impulse's 6, 7: each kernel passes the
code of its ``drain_ccw`` (``d0``; the two drains are d0 and d0 + 1).

Every rule is a compiled function of its own, called by the kernels (numba compiles and caches
it once for both kernels and every plant; LLVM inlines it where that pays). Inlined at numba's
IR level instead (``inline="always"``, until 2026-12-24), the rules made the first compile of
every kernel that uses them 16–22 % dearer and the sample no cheaper (docs/decisions.md, "The
shared rules called, not inlined").

The shared blocks ``C_*`` (:data:`CFG_FIELDS`) and ``S_*`` (:data:`MEM_FIELDS`) open both
kernels' configuration and memory arrays, each kernel's own slots follow them.
"""

import math

from dipc._util.jit import njit
from dipc._util.scalar import FAST

APPROACH, HOLD, DRIVE_CCW, DRIVE_CW, BRAKE, COAST = range(6)
#: the modes both kernels share, by code
MODE_NAMES = ("approach", "hold", "drive_ccw", "drive_cw", "brake", "coast")
INIT = -1   # before the first step: the first step picks approach or hold (or the paper's balance)
#: a maneuver's answer "still moving in its direction": the kernel asks Case I whether |ψ̇| peaked
PEAK = -2
#: the laws a mode applies (:func:`law`)
LAW_APPROACH, LAW_CASE1, LAW_CASE2 = range(3)

#: the shared block of the configuration array, slot by slot (angles in rad, times in s)
CFG_FIELDS = ("k1", "k1_drain", "k2", "k3", "alpha", "e_tol", "rest_tol", "a_min", "margin",
              "t_stall", "t_coast_max", "dt", "phi_target", "phi_tol", "top_margin", "v_catch",
              "brake_at_peak", "zoh", "w1", "a1_max", "brake_decel", "approach_brake")
(C_K1, C_K1_DRAIN, C_K2, C_K3, C_ALPHA, C_E_TOL, C_REST_TOL, C_A_MIN, C_MARGIN, C_T_STALL,
 C_T_COAST_MAX, C_DT, C_PHI_TARGET, C_PHI_TOL, C_TOP_MARGIN, C_V_CATCH, C_BRAKE_AT_PEAK, C_ZOH,
 C_W1, C_A1_MAX, C_BRAKE_DECEL, C_APPROACH_BRAKE) = range(len(CFG_FIELDS))
N_CFG = len(CFG_FIELDS)

#: the shared slots of the memory array
MEM_FIELDS = ("mode", "t_mode", "maneuvers", "drains", "t_pump_end", "phi_target", "retarget",
              "prev_psi", "prev_w", "coast_ready", "n_missed")
(S_MODE, S_T_MODE, S_MANEUVERS, S_DRAINS, S_T_PUMP_END, S_PHI_TARGET, S_RETARGET, S_PREV_PSI,
 S_PREV_W, S_COAST_READY, S_N_MISSED) = range(len(MEM_FIELDS))
N_MEM = len(MEM_FIELDS)


@njit(**FAST)
def clip(v, lim):
    if v > lim:
        return lim
    if v < -lim:
        return -lim
    return v


@njit(**FAST)
def sign(v):
    return 1.0 if v >= 0.0 else -1.0


@njit(**FAST)
def reset_memory(cfg, mem):
    """Mode INIT, no maneuvers, times not yet come (NaN), the approach's first target."""
    for i in range(mem.shape[0]):
        mem[i] = 0.0
    mem[S_MODE] = INIT
    mem[S_T_PUMP_END] = math.nan
    mem[S_PHI_TARGET] = cfg[C_PHI_TARGET]


@njit(**FAST)
def enter(mem, new, t, d0):
    """Book-keeping of a mode switch: the counters, the end of the pump, the mode's start."""
    if new == DRIVE_CCW or new == DRIVE_CW:
        mem[S_MANEUVERS] += 1.0
    elif new == d0 or new == d0 + 1:
        mem[S_DRAINS] += 1.0
    elif new == COAST:
        mem[S_T_PUMP_END] = t
        mem[S_COAST_READY] = 0.0
    mem[S_MODE] = new
    mem[S_T_MODE] = t


@njit(**FAST)
def first_mode(cfg, mem, t, held, psid, phi, d0):
    """The first step's mode (entered): HOLD when the held coordinates are at their targets
    (``held``) and the pumping link at rest inside the interval, else APPROACH."""
    if held and abs(psid) < cfg[C_REST_TOL] and abs(phi) <= cfg[C_ALPHA]:
        mode = HOLD
    else:
        mode = APPROACH
        mem[S_PHI_TARGET] = cfg[C_PHI_TARGET]
    enter(mem, mode, t, d0)
    return mode


@njit(**FAST)
def stop_distance(cfg, psid):
    """How far the pumping link turns while braking: ψ̇·(1/k3 + dt) (the paper's exponential
    brake), or ψ̇²/(2·brake_decel) when a known torque limit caps the deceleration."""
    d = psid * (1.0 / cfg[C_K3] + cfg[C_DT])
    if cfg[C_BRAKE_DECEL] > 0.0:
        d2 = 0.5 * psid * abs(psid) / cfg[C_BRAKE_DECEL] + psid * cfg[C_DT]
        if abs(d2) > abs(d):
            d = d2
    return d


@njit(**FAST)
def approach_next(cfg, mem, held, phi, psid):
    """In APPROACH (Sec. V step 2): HOLD once the held coordinates are home (``held``) and the
    pumping link at rest at its target; with ``approach_brake``, BRAKE when it is at its target
    but not at rest and the brake's stop keeps it inside the interval; else APPROACH."""
    alpha = cfg[C_ALPHA]
    if held and abs(phi - mem[S_PHI_TARGET]) < cfg[C_PHI_TOL] and abs(phi) <= alpha:
        if abs(psid) < cfg[C_REST_TOL]:
            return HOLD
        if cfg[C_APPROACH_BRAKE] > 0.5 and abs(phi + stop_distance(cfg, psid)) <= alpha:
            return BRAKE
    return APPROACH


@njit(**FAST)
def rest_gain(cfg, mem, en, target, d0):
    """In HOLD (Sec. V 3a-b): (k1, the first mode of the maneuver) to pump (E_n below its
    target) or drain (above), or (0, COAST) when E_n has reached it."""
    etol = cfg[C_TOP_MARGIN] if mem[S_RETARGET] > 0.5 else cfg[C_E_TOL]
    if en < target - etol:
        return cfg[C_K1], DRIVE_CCW
    if en > target + etol:
        return cfg[C_K1_DRAIN], d0
    return 0.0, COAST


@njit(**FAST)
def rest_start(cfg, mem, t, phi, a1, base):
    """In HOLD with a maneuver to make: start it in the direction of the Case I acceleration
    ``a1`` when that is large enough and leaves room in the interval. Else keep holding (the
    passive link swings on and the direction turns); a hold that lasts with nothing to push (an
    equilibrium of Case I) moves the pumping link to the other side of the interval."""
    direction = sign(a1)
    room = cfg[C_ALPHA] - direction * phi
    if abs(a1) >= cfg[C_A_MIN] and room > cfg[C_MARGIN]:
        return base if direction > 0.0 else base + 1
    if t - mem[S_T_MODE] > cfg[C_T_STALL]:
        mem[S_PHI_TARGET] = -sign(phi) * abs(cfg[C_PHI_TARGET])
        return APPROACH
    return HOLD


@njit(**FAST)
def coast_or_upright(cfg, mem, v_top):
    """In HOLD with the energy reached: COAST, unless the passive link would reach its top over
    the pumping link held here outside the catch region (V = ``v_top``): a coast from there
    misses again and again, so the approach brings the pumping link upright first."""
    if v_top > cfg[C_V_CATCH]:
        mem[S_PHI_TARGET] = 0.0
        return APPROACH
    return COAST


@njit(**FAST)
def brake_next(cfg, mem, t, psid):
    """In BRAKE: HOLD at rest; or, once the brake has run 10 time constants, nearly at rest (a
    plant that differs from the model leaves the link creeping at (torque error)/(J_eff·k3),
    which must not stall the pump, while a brake slowed by a torque limit must still finish)."""
    rest_tol = cfg[C_REST_TOL]
    if abs(psid) < rest_tol or (t - mem[S_T_MODE] > 10.0 / cfg[C_K3] + 2.0 * cfg[C_DT]
                                and abs(psid) < 20.0 * rest_tol):
        return HOLD
    return BRAKE


@njit(**FAST)
def coast_missed(cfg, mem, t, top, w, psid):
    """In COAST: has the passive link passed its top (its angle from upright ``top`` changed
    sign near it), or turned back (its absolute rate ``w`` did), without being caught? Counted
    once the pumping link is at rest (rate ``psid``); also when the coast lasts too long."""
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
def after_coast(mem, missed):
    """COAST, or HOLD after a miss: pump or drain again, now to the energy of the passive link
    upright over the pumping link (the retarget of :func:`rest_gain`)."""
    if missed:
        mem[S_RETARGET] = 1.0
        mem[S_N_MISSED] += 1.0
        return HOLD
    return COAST


@njit(**FAST)
def pump_next(cfg, mem, t, mode, en_stop, target, stop_at, psid, d0):
    """In a maneuver (drive or drain): COAST once the energy after the stop ``en_stop`` reaches
    the target (Sec. V 3b), BRAKE at the edge of the interval (the stop point ``stop_at``), when
    the link turned back or never got going; :data:`PEAK` while it moves on in its direction
    and ``brake_at_peak`` asks whether |ψ̇| peaked (:func:`peak_next`)."""
    drain = mode >= d0
    direction = 1.0 if (mode == DRIVE_CCW or mode == d0) else -1.0
    if (not drain and en_stop >= target) or (drain and en_stop <= target):
        return COAST
    if direction * stop_at >= cfg[C_ALPHA]:
        return BRAKE
    if direction * psid > cfg[C_REST_TOL]:
        return PEAK if cfg[C_BRAKE_AT_PEAK] > 0.5 else mode
    if direction * psid < -cfg[C_REST_TOL]:
        return BRAKE
    if t - mem[S_T_MODE] > cfg[C_T_STALL]:
        return BRAKE
    return mode


@njit(**FAST)
def peak_next(mode, a1, psid):
    """BRAKE when the Case I acceleration ``a1`` opposes the rate (|ψ̇| peaked: more of Case I
    would hand energy back), else the maneuver goes on."""
    return BRAKE if a1 * psid < 0.0 else mode


@njit(**FAST)
def gain_of(cfg, mode, d0):
    """k1 of a maneuver: the drive's, or the drain's."""
    return cfg[C_K1_DRAIN] if mode >= d0 else cfg[C_K1]


@njit(**FAST)
def law(cfg, mode, d0):
    """(law, gain) of a swing-up mode: the approach; Case I with the drive's or the drain's k1;
    Case II with k3 (hold, brake, coast)."""
    if mode == APPROACH:
        return LAW_APPROACH, 0.0
    if mode == DRIVE_CCW or mode == DRIVE_CW:
        return LAW_CASE1, cfg[C_K1]
    if mode == d0 or mode == d0 + 1:
        return LAW_CASE1, cfg[C_K1_DRAIN]
    return LAW_CASE2, cfg[C_K3]
