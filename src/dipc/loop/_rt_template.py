"""The real-time step, as a template: one control period of a compiled controller for hardware.

Rendered per (plant, controller) pair like ``_template.py`` (see :mod:`dipc.loop`). A
measurement with an entry that is not finite or beyond its plausible bound, and a sample whose
command is not finite, give zeros and FAULT with the controller's memory unchanged: a hardware
loop never gets a command computed from garbage.

``rt_step_rig`` is the same step behind the rig's estimator (:mod:`dipc.rig`): it takes the
encoders' positions (one per coordinate), makes the state with the estimator and the delay
predictor the closed loop runs (``dipc.loop._estimator``), and keeps each command for them.
"""

import math

from dipc._jit import njit
from dipc._physics import FAST
from dipc.loop._estimator import estimate, push_command

# BINDINGS
from dipc.plants._dipc_kernels import N_INPUT, N_STATE, input_tuple, param_tuple, rk4_step, state_tuple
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
def rt_step_rig(ws, t, y):
    """(inputs …, mode code) for the encoders' positions ``y`` (one per coordinate) at ``t``.

    The workspace of :func:`rt_step`, then the rig's configuration, the estimator's memory and
    model, and scratch for a state, the estimate and an input.
    """
    nc, nm = int(ws[H_CFG]), int(ws[H_MEM])
    nrc, nem, npe = int(ws[H_RC]), int(ws[H_EM]), int(ws[H_PE])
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
    for q in range(N_STATE // 2):
        if not abs(y[q]) <= lim[2 * q]:  # also catches NaN
            return input_tuple(zero) + (FAULT,)
        ys[2 * q] = y[q]
        ys[2 * q + 1] = 0.0
    mem = ws[a:a + nm]
    for j in range(nm):
        ws[a + nm + j] = mem[j]
    k = int(em[1])
    estimate(k, ys, yest, rc, em, param_tuple(pe), ubuf, rk4_step, state_tuple, input_tuple)
    u = ctrl_step(t, state_tuple(yest), mem, *ctrl_prepare(ws[N_HEAD:a]))
    for i in range(N_INPUT):
        if not math.isfinite(u[i]):
            for j in range(nm):
                mem[j] = ws[a + nm + j]
            push_command(em, rc, k, input_tuple(zero), N_STATE)
            em[1] = k + 1
            return input_tuple(zero) + (FAULT,)
    push_command(em, rc, k, u, N_STATE)
    em[1] = k + 1
    slot = int(ws[H_MODE])
    return u + ((int(mem[slot]) if slot >= 0 else 0),)
