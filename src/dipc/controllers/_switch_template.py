"""The Switch controller's compiled kernels, as a template rendered for a (swing, catch) pair.

Like the closed loop (``dipc/loop/_template.py``) this source is rendered by
:mod:`dipc.controllers.switch`: the ``BINDINGS`` block becomes imports of the two controllers'
kernels, ``SWING_CTX`` / ``CATCH_CTX`` the names of their context items. Memory: ``mem[0]`` the
mode (the swing controller's modes 0 … k−1, then ``k`` = caught), ``mem[1]`` the time of the
last switch, ``mem[2]`` the number of switches into the catch, then the swing controller's
memory and the catch controller's. Configuration: the switch's block (``k``, the enter and leave
levels, the sizes of the sub-blocks), then the cost-to-go V(e) = eᵀPe of the catch (target,
angle flags, P), then the swing and the catch configurations.
"""

import math

from dipc._util.jit import njit
from dipc._util.scalar import FAST, wrap_angle
from dipc.controllers.lqr import prepare as catch_prepare

# BINDINGS
from dipc.controllers.lqr import prepare as swing_prepare
from dipc.controllers.lqr import reset as catch_reset
from dipc.controllers.lqr import reset as swing_reset
from dipc.controllers.lqr import step_2 as catch_step
from dipc.controllers.lqr import step_2 as swing_step

# END BINDINGS

# the switch's own block of the configuration, and its memory slots
W_K, W_ENTER, W_LEAVE, W_N, W_SWING_MODE_SLOT, W_NA_CFG, W_NB_CFG, W_NA_MEM, W_NB_MEM = range(9)
N_W = 9
M_MODE, M_T_SWITCH, M_CATCHES = range(3)
N_M = 3


@njit(**FAST)
def prepare(c):
    """(switch block, target, angle flags, P, swing context …, catch context …)."""
    n = int(c[W_N])
    a = N_W
    target = c[a:a + n]
    angle = c[a + n:a + 2 * n]
    pm = c[a + 2 * n:a + 2 * n + n * n].reshape((n, n))
    a += 2 * n + n * n
    ca = c[a:a + int(c[W_NA_CFG])]
    cb = c[a + int(c[W_NA_CFG]):a + int(c[W_NA_CFG]) + int(c[W_NB_CFG])]
    return (c[:N_W], target, angle, pm) + swing_prepare(ca) + catch_prepare(cb)


@njit(**FAST)
def _value(y, target, angle, pm):
    n = target.shape[0]
    v = 0.0
    for i in range(n):
        ei = y[i] - target[i]
        if angle[i] > 0.5:
            ei = wrap_angle(ei)
        row = 0.0
        for j in range(n):
            ej = y[j] - target[j]
            if angle[j] > 0.5:
                ej = wrap_angle(ej)
            row += pm[i, j] * ej
        v += ei * row
    return v


@njit(**FAST)
def reset(mem, w, target, angle, pm, SWING_CTX, CATCH_CTX):
    mem[M_MODE] = -1.0
    mem[M_T_SWITCH] = math.nan
    mem[M_CATCHES] = 0.0
    na = int(w[W_NA_MEM])
    swing_reset(mem[N_M:N_M + na], SWING_CTX)
    catch_reset(mem[N_M + na:N_M + na + int(w[W_NB_MEM])], CATCH_CTX)


@njit(**FAST)
def step(t, y, mem, w, target, angle, pm, SWING_CTX, CATCH_CTX):
    """Swing up until the catch's cost-to-go falls to the enter level, then catch; back to the
    swing controller (reset) if it rises above the leave level."""
    k = w[W_K]
    na = int(w[W_NA_MEM])
    ma = mem[N_M:N_M + na]
    mb = mem[N_M + na:N_M + na + int(w[W_NB_MEM])]
    caught = mem[M_MODE] == k
    v = _value(y, target, angle, pm)
    if not caught and v <= w[W_ENTER]:
        caught = True
        mem[M_T_SWITCH] = t
        mem[M_CATCHES] += 1.0
        catch_reset(mb, CATCH_CTX)
    elif caught and v > w[W_LEAVE]:
        caught = False
        mem[M_T_SWITCH] = t
        swing_reset(ma, SWING_CTX)
    if caught:
        mem[M_MODE] = k
        return catch_step(t, y, mb, CATCH_CTX)
    u = swing_step(t, y, ma, SWING_CTX)
    slot = int(w[W_SWING_MODE_SLOT])
    mem[M_MODE] = ma[slot] if slot >= 0 else 0.0
    return u

