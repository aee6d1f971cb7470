"""The real-time step, as a template: one control period of a compiled controller for hardware.

Rendered per (plant, controller) pair like ``_template.py`` (see :mod:`dipc.loop`). A
measurement with an entry that is not finite or beyond its plausible bound, and a sample whose
command is not finite, give zeros and FAULT with the controller's memory unchanged: a hardware
loop never gets a command computed from garbage.
"""

import math

from dipc._jit import njit
from dipc._physics import FAST

# BINDINGS
from dipc.plants._dipc_kernels import N_INPUT, N_STATE, input_tuple, state_tuple
from dipc.controllers._albahkali_kernels import prepare as ctrl_prepare
from dipc.controllers._albahkali_kernels import reset as ctrl_reset
from dipc.controllers._albahkali_kernels import step as ctrl_step
# END BINDINGS

FAULT = -2
#: the workspace header: the lengths of the configuration and of the memory, the mode slot
H_CFG, H_MEM, H_MODE = range(3)
N_HEAD = 3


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
