"""The ``hybrid`` controller's compiled kernels, as a template rendered for its recovering
controller (:mod:`dipc.controllers.hybrid`).

The ``BINDINGS`` block becomes imports of the recovering controller's kernels (the impulse
method's rendered switch) and ``RECOVER_CTX`` the names of its context items; the plan's
kernels are trajopt's (:mod:`dipc.controllers._trajopt_kernels`), whose context is
(head, ref, k, target, angle, ueq, out). Memory: ``mem[0]`` the mode (0 track, 1 balance —
trajopt's or the recovering controller's catch —, 2 + c the recovering controller's mode c),
``mem[1]`` 1 once recovering, ``mem[2]`` the time it took over, ``mem[3]`` the count of
samples in a row above the level, ``mem[4]`` the plan's clock's shift (``resync``), then
trajopt's memory and the recovering controller's. Configuration: the hybrid's block, the
matrix P of the off-plan measure (:func:`~dipc.controllers._trajopt_kernels.off_plan`),
trajopt's and the recovering controller's configurations.
"""

import math

from dipc._util.jit import njit
from dipc._util.scalar import FAST
from dipc.controllers._trajopt_kernels import H_SOLVED, H_T, nearest_point, off_plan
from dipc.controllers._trajopt_kernels import M_MODE as PLAN_MODE
from dipc.controllers._trajopt_kernels import prepare as plan_prepare
from dipc.controllers._trajopt_kernels import reset as plan_reset

# BINDINGS
from dipc.controllers._trajopt_kernels import step_1 as plan_step
from dipc.controllers.lqr import prepare as recover_prepare
from dipc.controllers.lqr import reset as recover_reset
from dipc.controllers.lqr import step_1 as recover_step

# END BINDINGS

# the hybrid's block of the configuration, and its memory slots
(W_N, W_TRACK, W_BALANCE, W_NA_CFG, W_NB_CFG, W_NA_MEM, W_NB_MEM, W_B_MODE_SLOT, W_B_CATCH,
 W_PERSIST, W_RESYNC) = range(11)
N_W = 11
M_MODE, M_RECOVERING, M_T_RECOVER, M_ABOVE, M_SHIFT = range(5)
N_M = 5
TRACK, BALANCE, RECOVER0 = 0, 1, 2


@njit(**FAST)
def prepare(c):
    """(hybrid block, P after it row by row; trajopt's context …; the recovering one's …)."""
    n = int(c[W_N])
    a = N_W + n * n
    ca = c[a:a + int(c[W_NA_CFG])]
    cb = c[a + int(c[W_NA_CFG]):a + int(c[W_NA_CFG]) + int(c[W_NB_CFG])]
    return (c[:a],) + plan_prepare(ca) + recover_prepare(cb)


@njit(**FAST)
def reset(mem, w, head, ref, k, target, angle, ueq, out, RECOVER_CTX):
    mem[M_RECOVERING] = 0.0
    mem[M_T_RECOVER] = math.nan
    mem[M_ABOVE] = 0.0
    mem[M_SHIFT] = 0.0
    na = int(w[W_NA_MEM])
    plan_reset(mem[N_M:N_M + na], head, ref, k, target, angle, ueq, out)
    mem[M_MODE] = mem[N_M + PLAN_MODE]
    recover_reset(mem[N_M + na:N_M + na + int(w[W_NB_MEM])], RECOVER_CTX)


@njit(**FAST)
def step(t, y, mem, w, head, ref, k, target, angle, ueq, out, RECOVER_CTX):
    """Trajopt (track, then balance) while the state's off-plan measure stays within the
    level of its phase; from the W_PERSIST-th sample in a row above it on, the recovering controller (reset
    then) — unless, with W_RESYNC while tracking, the plan's point nearest the state is within
    the level: then the plan's clock is set to that point's time and trajopt goes on."""
    na = int(w[W_NA_MEM])
    ma = mem[N_M:N_M + na]
    nb = int(w[W_NB_MEM])
    mb = mem[N_M + na:N_M + na + nb]
    if mem[M_RECOVERING] < 0.5:
        tp = t + mem[M_SHIFT]
        tracking = head[H_SOLVED] > 0.5 and tp < head[H_T]
        level = w[W_TRACK] if tracking else w[W_BALANCE]
        e = mem[N_M + na + nb:N_M + na + nb + int(w[W_N])]   # the error's scratch, after both memories
        if off_plan(tp, y, head, ref, target, angle, w[N_W:], e) > level:
            mem[M_ABOVE] += 1.0
        else:
            mem[M_ABOVE] = 0.0
        if tracking and w[W_RESYNC] > 0.5 and mem[M_ABOVE] >= w[W_PERSIST]:
            i, v = nearest_point(y, ref, angle, w[N_W:], e)
            if v <= level:
                mem[M_SHIFT] = head[H_T] * i / (ref.shape[0] - 1) - t
                mem[M_ABOVE] = 0.0
        if mem[M_ABOVE] < w[W_PERSIST]:
            u = plan_step(t + mem[M_SHIFT], y, ma, head, ref, k, target, angle, ueq, out)
            mem[M_MODE] = ma[PLAN_MODE]
            return u
        mem[M_RECOVERING] = 1.0
        mem[M_T_RECOVER] = t
        recover_reset(mb, RECOVER_CTX)
    u = recover_step(t, y, mb, RECOVER_CTX)
    c = mb[int(w[W_B_MODE_SLOT])]
    mem[M_MODE] = BALANCE if c == w[W_B_CATCH] else RECOVER0 + c
    return u
