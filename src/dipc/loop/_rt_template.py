"""The real-time step, as a template: one control period of a compiled controller for hardware.

Rendered per (plant, controller) pair like ``_template.py`` (see :mod:`dipc.loop`). A
measurement with an entry that is not finite or beyond its plausible bound, and a sample whose
command is not finite, give zeros and FAULT with the controller's memory unchanged: a hardware
loop never gets a command computed from garbage.

``rt_step_rig`` is the same step behind the rig's estimator (:mod:`dipc.rig`): it takes the
encoders' positions (one per coordinate), makes the state with the estimator and the delay
predictor the closed loop runs (``dipc.loop._estimator``), and keeps each command for them.
It also refuses a position that jumped further than its plausible rate allows, and an estimate
that is not finite or not plausible, with the estimator's memory restored too (one encoder
glitch used to leave the observer's estimate at NaN, every later sample a FAULT).
"""

import math

from dipc._util.jit import njit
from dipc._util.scalar import FAST
from dipc.loop._estimator import estimate, push_command
from dipc.sim.rig import RC_DT, RC_PREDICT

# BINDINGS
from dipc.plants.dipc.kernels import N_INPUT, N_STATE, input_tuple, param_tuple, rk4_step, state_tuple
from dipc.controllers._albahkali_kernels import prepare as ctrl_prepare
from dipc.controllers._albahkali_kernels import reset as ctrl_reset
from dipc.controllers._albahkali_kernels import step as ctrl_step
# END BINDINGS

FAULT = -2
#: the workspace header: the lengths of the configuration and of the memory, the mode slot;
#: with a rig, the lengths of its configuration, of the estimator's memory and of its model
H_CFG, H_MEM, H_MODE, H_RC, H_EM, H_PE = range(6)
N_HEAD = 6


@njit(**FAST)
def rt_step(ws, t, y):
    """(inputs …, mode code) for the measurement ``y`` (an array or a tuple) at time ``t``.

    ``ws`` is one array: the header, the packed configuration, the memory, a copy of the memory,
    the plausible bound of each measurement and zeros for the inputs (one array, so a call
    unboxes one argument: each array argument costs about 0.1 µs).
    """
    nc, nm = int(ws[H_CFG]), int(ws[H_MEM])
    a = N_HEAD + nc
    lim = ws[a + 2 * nm:a + 2 * nm + N_STATE]
    zero = ws[a + 2 * nm + N_STATE:a + 2 * nm + N_STATE + N_INPUT]
    for j in range(N_STATE):
        if not abs(y[j]) <= lim[j]:  # also catches NaN
            return input_tuple(zero) + (FAULT,)
    mem = ws[a:a + nm]
    for j in range(nm):
        ws[a + nm + j] = mem[j]
    u = ctrl_step(t, state_tuple(y), mem, *ctrl_prepare(ws[N_HEAD:a]))
    for i in range(N_INPUT):
        if not math.isfinite(u[i]):
            for j in range(nm):
                mem[j] = ws[a + nm + j]
            return input_tuple(zero) + (FAULT,)
    slot = int(ws[H_MODE])
    return u + ((int(mem[slot]) if slot >= 0 else 0),)


@njit(**FAST)
def rt_reset(ws):
    nc, nm = int(ws[H_CFG]), int(ws[H_MEM])
    ctrl_reset(ws[N_HEAD + nc:N_HEAD + nc + nm], *ctrl_prepare(ws[N_HEAD:N_HEAD + nc]))
    b = N_HEAD + nc + 2 * nm + N_STATE + N_INPUT + int(ws[H_RC])
    for j in range(int(ws[H_EM])):   # the estimator forgets everything too
        ws[b + j] = 0.0


@njit(**FAST)
def _implausible_jump(y, t, em, gl, nq):
    """Whether a position moved further from the last accepted one than its coordinate's
    plausible rate allows over the time between them, plus two encoder steps (``gl``: the
    rates, the slacks, the last accepted positions and their time)."""
    if em[0] == 0.0:          # no sample accepted since the start or a reset
        return False
    elapsed = t - gl[3 * nq]
    for q in range(nq):
        if not abs(y[q] - gl[2 * nq + q]) <= gl[q] * elapsed + gl[nq + q]:
            return True
    return False


@njit(**FAST)
def _implausible_estimate(yest, lim, gl, nq):
    """Whether an estimate is not finite, or a position out of bounds, or a rate not plausible."""
    for q in range(nq):
        if not abs(yest[2 * q]) <= lim[2 * q] or not abs(yest[2 * q + 1]) <= gl[q]:
            return True
    return False


#: samples a refused stretch may last for the estimator to coast over it (1 s at 1 kHz); after
#: a longer one it starts again, at rest where the encoders say (as after a reset)
MAX_COAST = 1000


@njit(**FAST)
def _coast(t, ys, yest, rc, em, pe, ubuf, gl, zero, nq):
    """Carry the estimator over the samples refused since the last accepted one (their
    commands were zero), as if the encoders had read the straight line from the last accepted
    positions to the positions in ``ys``, then estimate the sample at ``t`` from them (in
    ``yest``); returns its sample count. One call site of the estimator for both (inlined at
    two, numba compiled it twice into the module), and no measurement among the arguments, so
    a tuple measurement compiles no second copy of it."""
    k = int(em[1])
    gap = 0
    if em[0] != 0.0:
        gap = max(int(math.floor((t - gl[3 * nq]) / rc[RC_DT] + 0.5)) - 1, 0)  # (t repeated: 0)
        if gap > MAX_COAST:
            em[0] = 0.0
            gap = 0
    y = state_tuple(ys)
    pred = rc[RC_PREDICT]
    for i in range(gap + 1):
        coasted = i < gap
        for q in range(nq):
            ys[2 * q] = gl[2 * nq + q] + (y[2 * q] - gl[2 * nq + q]) * (i + 1) / (gap + 1) \
                if coasted else y[2 * q]
        rc[RC_PREDICT] = 0.0 if coasted else pred  # (a coasted sample's prediction is unused)
        estimate(k, ys, yest, rc, em, param_tuple(pe), ubuf, rk4_step, state_tuple, input_tuple)
        if coasted:
            push_command(em, rc, k, input_tuple(zero), N_STATE)
            k += 1
    em[1] = k
    return k


@njit(**FAST)
def rt_step_rig(ws, t, y):
    """(inputs …, mode code) for the encoders' positions ``y`` (one per coordinate) at ``t``.

    The workspace of :func:`rt_step`, then the rig's configuration, the estimator's memory and
    model, scratch for a state, the estimate and an input, the glitch guard (each coordinate's
    plausible rate and slack, the last accepted positions and their time) and a copy of the
    estimator's memory. A sample refused (see the module) gives zeros and FAULT with both
    memories as they were: a refused sample is a sample never taken.
    """
    nc, nm = int(ws[H_CFG]), int(ws[H_MEM])
    nrc, nem, npe = int(ws[H_RC]), int(ws[H_EM]), int(ws[H_PE])
    nq = N_STATE // 2
    a = N_HEAD + nc
    lim = ws[a + 2 * nm:a + 2 * nm + N_STATE]
    b = a + 2 * nm + N_STATE
    zero = ws[b:b + N_INPUT]
    b += N_INPUT
    rc = ws[b:b + nrc]
    em = ws[b + nrc:b + nrc + nem]
    pe = ws[b + nrc + nem:b + nrc + nem + npe]
    c = b + nrc + nem + npe
    ys = ws[c:c + N_STATE]
    yest = ws[c + N_STATE:c + 2 * N_STATE]
    ubuf = ws[c + 2 * N_STATE:c + 2 * N_STATE + N_INPUT]
    g = c + 2 * N_STATE + N_INPUT
    gl = ws[g:g + 3 * nq + 1]
    emb = ws[g + 3 * nq + 1:g + 3 * nq + 1 + nem]
    for q in range(nq):
        if not abs(y[q]) <= lim[2 * q]:  # also catches NaN
            return input_tuple(zero) + (FAULT,)
    if _implausible_jump(y, t, em, gl, nq):
        return input_tuple(zero) + (FAULT,)
    mem = ws[a:a + nm]
    for j in range(nm):
        ws[a + nm + j] = mem[j]
    for j in range(nem):
        emb[j] = em[j]
    for q in range(nq):
        ys[2 * q] = y[q]
        ys[2 * q + 1] = 0.0
    k = _coast(t, ys, yest, rc, em, pe, ubuf, gl, zero, nq)
    u = input_tuple(zero)
    ok = not _implausible_estimate(yest, lim, gl, nq)
    if ok:
        u = ctrl_step(t, state_tuple(yest), mem, *ctrl_prepare(ws[N_HEAD:a]))
        for i in range(N_INPUT):
            ok = ok and math.isfinite(u[i])
    if not ok:
        for j in range(nm):
            mem[j] = ws[a + nm + j]
        for j in range(nem):
            em[j] = emb[j]
        return input_tuple(zero) + (FAULT,)
    push_command(em, rc, k, u, N_STATE)
    em[1] = k + 1
    for q in range(nq):
        gl[2 * nq + q] = y[q]
    gl[3 * nq] = t
    slot = int(ws[H_MODE])
    return u + ((int(mem[slot]) if slot >= 0 else 0),)
