"""The compiled kernels of the registry's ``trajopt``: track a planned swing-up with a
time-varying LQR, then balance with the generic LQR (:mod:`dipc.controllers.trajopt` plans).

Configuration (:data:`LAYOUT`, for P reference points): a head (P, the plan's length T, whether
a plan was found, the solve time), then per point the planned state (6), the planned inputs (2)
and the TVLQR gain (2×6, row by row), then the catch LQR's gain (2×6), the target, the angle
flags and its u*. The points are the collocation points, knots and midpoints, equally spaced by
T/(P − 1); within each interval the state, the inputs and the gain are the quadratic through its
knot, midpoint and next knot (:func:`lagrange`: Hermite–Simpson's model of the inputs, and
exact at the points).

Step: for t < T (mode ``track``) u = u_ref(t) + K(t)·(x_ref(t) − y), the angle errors wrapped;
from T on (mode ``balance``) the LQR's law about the target (:func:`dipc.controllers.lqr._law`).
Without a plan (the solver failed) the LQR runs from the first sample.
"""

from __future__ import annotations

import math

from dipc._util.jit import njit
from dipc._util.scalar import FAST, wrap_angle
from dipc.controllers.lqr import _law

N_S, N_U = 6, 2
#: per reference point: state, inputs, gain
ROW = N_S + N_U + N_U * N_S
#: the head of the configuration
H_POINTS, H_T, H_SOLVED, H_SOLVE_TIME = range(4)
N_HEAD = 4
#: the memory: mode code, solve time, plan found (1/0), the largest |x_ref − y| entry at the
#: first sample (NaN until then: a run from another state than the plan's start shows here)
M_MODE, M_SOLVE_TIME, M_SOLVED, M_START_ERROR = range(4)
N_MEM = 4
TRACK, BALANCE = 0, 1


@njit(**FAST)
def lagrange(tau):
    """The weights of the quadratic through an interval's knot, midpoint and next knot at
    τ ∈ [0, 1] of the interval (Hermite–Simpson's own model of the inputs)."""
    return (2.0 * tau - 1.0) * (tau - 1.0), 4.0 * tau * (1.0 - tau), tau * (2.0 * tau - 1.0)


@njit(**FAST)
def prepare(c):
    """(head, reference rows (P × ROW), catch gain (2×6), target, angle flags, u*, scratch)."""
    p = int(c[H_POINTS])
    a = N_HEAD
    ref = c[a:a + p * ROW].reshape((p, ROW))
    a += p * ROW
    k = c[a:a + N_U * N_S].reshape((N_U, N_S))
    a += N_U * N_S
    target = c[a:a + N_S]
    angle = c[a + N_S:a + 2 * N_S]
    ueq = c[a + 2 * N_S:a + 2 * N_S + N_U]
    return c[:N_HEAD], ref, k, target, angle, ueq, c[a + 2 * N_S + N_U:a + 2 * N_S + 2 * N_U]


@njit(**FAST)
def reset(mem, head, ref, k, target, angle, ueq, out):
    mem[M_MODE] = TRACK if head[H_SOLVED] > 0.5 else BALANCE
    mem[M_SOLVE_TIME] = head[H_SOLVE_TIME]
    mem[M_SOLVED] = head[H_SOLVED]
    mem[M_START_ERROR] = math.nan


@njit(**FAST)
def step(t, y, mem, head, ref, k, target, angle, ueq, out):
    """One sample: track the plan while t < T, then (and without a plan) the LQR catch."""
    big_t = head[H_T]
    if head[H_SOLVED] > 0.5 and t < big_t:
        mem[M_MODE] = TRACK
        n = (ref.shape[0] - 1) // 2        # intervals
        s = t / big_t * n
        iv = int(s)
        if iv >= n:
            iv = n - 1
        if iv < 0:
            iv = 0
        w0, w1, w2 = lagrange(s - iv)
        i = 2 * iv
        first = math.isnan(mem[M_START_ERROR])
        if first:
            mem[M_START_ERROR] = 0.0
        for r in range(N_U):
            c = N_S + r
            v = w0 * ref[i, c] + w1 * ref[i + 1, c] + w2 * ref[i + 2, c]
            g0 = N_S + N_U + r * N_S
            for j in range(N_S):
                e = w0 * ref[i, j] + w1 * ref[i + 1, j] + w2 * ref[i + 2, j] - y[j]
                if angle[j] > 0.5:
                    e = wrap_angle(e)
                if first and abs(e) > mem[M_START_ERROR]:
                    mem[M_START_ERROR] = abs(e)
                c = g0 + j
                v += (w0 * ref[i, c] + w1 * ref[i + 1, c] + w2 * ref[i + 2, c]) * e
            out[r] = v
        return (out[0], out[1])
    mem[M_MODE] = BALANCE
    _law(y, k, target, angle, ueq, out)
    return (out[0], out[1])
