"""The compiled kernels of the registry's ``trajopt``: track a planned swing-up with a
time-varying LQR, then balance with the generic LQR (:mod:`dipc.controllers.trajopt` plans).

Configuration, for P reference points, n states and m inputs: a head (P, the plan's length T,
whether a plan was found, the solve time, n, m), then per point the planned state (n), the
planned inputs (m) and the TVLQR gain (m×n, row by row), then the catch LQR's gain (m×n), the
target, the angle flags and its u*. The points are the collocation points, knots and midpoints, equally spaced by
T/(P − 1); within each interval the state, the inputs and the gain are the quadratic through its
knot, midpoint and next knot (:func:`lagrange`: Hermite–Simpson's model of the inputs, and
exact at the points).

Step: for t < T (mode ``track``) u = u_ref(t) + K(t)·(x_ref(t) − y), the angle errors wrapped;
from T on (mode ``balance``) the LQR's law about the target (:func:`dipc.controllers.lqr._law`).
Without a plan (the solver failed) the LQR runs from the first sample. ``step_<m>`` for a plant
of m = 1 or 2 inputs (the pendubot's τ1; the DIPC's u1, u2).
"""

from __future__ import annotations

import math

import numpy as np

from dipc._util.jit import njit
from dipc._util.scalar import FAST, wrap_angle
from dipc.controllers.lqr import _law

#: the head of the configuration
H_POINTS, H_T, H_SOLVED, H_SOLVE_TIME, H_STATES, H_INPUTS = range(6)
N_HEAD = 6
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
def _where(t, big_t, points):
    """(first point of t's interval, its three Lagrange weights) on a plan of ``points``."""
    n = (points - 1) // 2        # intervals
    s = t / big_t * n
    iv = int(s)
    if iv >= n:
        iv = n - 1
    if iv < 0:
        iv = 0
    w0, w1, w2 = lagrange(s - iv)
    return 2 * iv, w0, w1, w2


@njit(**FAST)
def off_plan(t, y, head, ref, target, angle, pm, e):
    """eᵀ·P·e of the error e = y − x_ref(t) to the plan's state while t < T (with a plan), else
    to the target (angle errors wrapped): how far the run is from where the tracker wants it.
    ``pm`` holds P row by row (n·n numbers); ``e`` (n numbers) is overwritten with the error,
    so that a sample allocates nothing."""
    ns = target.shape[0]
    tracking = head[H_SOLVED] > 0.5 and t < head[H_T]
    i, w0, w1, w2 = 0, 0.0, 0.0, 0.0
    if tracking:
        i, w0, w1, w2 = _where(t, head[H_T], ref.shape[0])
    for j in range(ns):
        x = w0 * ref[i, j] + w1 * ref[i + 1, j] + w2 * ref[i + 2, j] if tracking else target[j]
        e[j] = y[j] - x
        if angle[j] > 0.5:
            e[j] = wrap_angle(e[j])
    return _quad(e, pm)


@njit(**FAST)
def _quad(e, pm):
    """eᵀ·P·e, P row by row in ``pm``."""
    ns = e.shape[0]
    v = 0.0
    for a in range(ns):
        for b in range(ns):
            v += e[a] * pm[a * ns + b] * e[b]
    return v


@njit(**FAST)
def nearest_point(y, ref, angle, pm, e):
    """(the plan's point i nearest ``y`` in the measure eᵀ·P·e, e = y − x_ref[i] with the angle
    errors wrapped; that measure): where a run knocked off the plan's clock is; ``e`` scratch."""
    best, at = math.inf, 0
    for i in range(ref.shape[0]):
        for j in range(e.shape[0]):
            e[j] = y[j] - ref[i, j]
            if angle[j] > 0.5:
                e[j] = wrap_angle(e[j])
        v = _quad(e, pm)
        if v < best:
            best, at = v, i
    return at, best


@njit(**FAST)
def prepare(c):
    """(head, reference rows (P × (n + m + m·n)), catch gain (m×n), target, angles, u*, scratch)."""
    p, ns, nu = int(c[H_POINTS]), int(c[H_STATES]), int(c[H_INPUTS])
    row = ns + nu + nu * ns
    a = N_HEAD
    ref = c[a:a + p * row].reshape((p, row))
    a += p * row
    k = c[a:a + nu * ns].reshape((nu, ns))
    a += nu * ns
    target = c[a:a + ns]
    angle = c[a + ns:a + 2 * ns]
    ueq = c[a + 2 * ns:a + 2 * ns + nu]
    return c[:N_HEAD], ref, k, target, angle, ueq, np.zeros(nu)


@njit(**FAST)
def reset(mem, head, ref, k, target, angle, ueq, out):
    mem[M_MODE] = TRACK if head[H_SOLVED] > 0.5 else BALANCE
    mem[M_SOLVE_TIME] = head[H_SOLVE_TIME]
    mem[M_SOLVED] = head[H_SOLVED]
    mem[M_START_ERROR] = math.nan


@njit(**FAST)
def _track(t, y, mem, head, ref, k, target, angle, ueq, out):
    """One sample into ``out``: track the plan while t < T, then (and without a plan) the LQR
    catch."""
    ns, nu = target.shape[0], out.shape[0]
    big_t = head[H_T]
    if head[H_SOLVED] > 0.5 and t < big_t:
        mem[M_MODE] = TRACK
        i, w0, w1, w2 = _where(t, big_t, ref.shape[0])
        first = math.isnan(mem[M_START_ERROR])
        if first:
            mem[M_START_ERROR] = 0.0
        for r in range(nu):
            c = ns + r
            v = w0 * ref[i, c] + w1 * ref[i + 1, c] + w2 * ref[i + 2, c]
            g0 = ns + nu + r * ns
            for j in range(ns):
                e = w0 * ref[i, j] + w1 * ref[i + 1, j] + w2 * ref[i + 2, j] - y[j]
                if angle[j] > 0.5:
                    e = wrap_angle(e)
                if first and abs(e) > mem[M_START_ERROR]:
                    mem[M_START_ERROR] = abs(e)
                c = g0 + j
                v += (w0 * ref[i, c] + w1 * ref[i + 1, c] + w2 * ref[i + 2, c]) * e
            out[r] = v
        return
    mem[M_MODE] = BALANCE
    _law(y, k, target, angle, ueq, out)


@njit(**FAST)
def step_1(t, y, mem, head, ref, k, target, angle, ueq, out):
    _track(t, y, mem, head, ref, k, target, angle, ueq, out)
    return (out[0],)


@njit(**FAST)
def step_2(t, y, mem, head, ref, k, target, angle, ueq, out):
    _track(t, y, mem, head, ref, k, target, angle, ueq, out)
    return (out[0], out[1])


#: the compiled step by the plant's number of inputs
STEPS = {1: step_1, 2: step_2}
