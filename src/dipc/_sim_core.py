"""The simulator's scalar core: hold-interval integration and the compiled closed loop.

``integrate_hold`` is the one place the plant is advanced in time; the Python loop of
:func:`dipc.sim.simulate` and the compiled loop :func:`run_supervised` both call it, so the two
paths produce the same trajectory to rounding.
"""

from __future__ import annotations

import math

import numpy as np

from . import _control_core as cc
from . import _physics as ph
from ._jit import njit
from ._physics import FAST, INLINE

# stop reasons
R_DURATION, R_NON_FINITE, R_RAIL, R_JOINT1 = range(4)
REASONS = ("duration", "non_finite", "rail_limit", "joint1_limit")

# metrics written by run_supervised (index into the metrics array)
(MX_U1, MX_U2, MX_X, MX_X_BEFORE, MX_T_PUMP_END, MX_T_BALANCE, MX_MANEUVERS, MX_DRAINS,
 MX_SUCCESS, MX_REASON, MX_T_END, MX_N_LOST, MX_F0, MX_F1, MX_F2, MX_F3, MX_F4, MX_F5,
 MX_WORK) = range(19)
N_METRICS = 19

# success tolerances (DESIGN.md): within 0.01 rad and 0.01 m of the upright, rates below 0.05/s
TOL_ANGLE, TOL_X, TOL_RATE = 0.01, 0.01, 0.05


@njit(**FAST)
def integrate_hold(p, x, xd, th1, th1d, th2, th2d, u1, u2, h, n):
    """Advance the plant by ``n`` RK4 steps of length ``h`` with the inputs held (ZOH).

    ``p`` (array or tuple) is taken as a tuple of floats once, so the RK4 steps run on
    registers, with no reference counting of an array in the inner loop.
    """
    pt = ph.param_tuple(p)
    for _ in range(n):
        x, xd, th1, th1d, th2, th2d = ph.rk4_step(pt, x, xd, th1, th1d, th2, th2d, u1, u2, h)
    return x, xd, th1, th1d, th2, th2d


@njit(**INLINE)
def check_limits(x, xd, th1, th1d, th2, th2d, rail, th1_lo, th1_hi):
    """Stop reason for a state (R_DURATION when the run may go on)."""
    if not (math.isfinite(x) and math.isfinite(xd) and math.isfinite(th1)
            and math.isfinite(th1d) and math.isfinite(th2) and math.isfinite(th2d)):
        return R_NON_FINITE
    if abs(x) > rail:
        return R_RAIL
    if th1 < th1_lo or th1 > th1_hi:
        return R_JOINT1
    return R_DURATION


@njit(**INLINE)
def is_balanced(x, xd, th1, th1d, th2, th2d):
    """Balanced at the upright: |x|, wrapped angle errors and all rates within the tolerances."""
    return (abs(x) <= TOL_X and abs(ph.wrap_angle(th1 - cc.HALF_PI)) <= TOL_ANGLE
            and abs(ph.wrap_angle(th2)) <= TOL_ANGLE and abs(xd) <= TOL_RATE
            and abs(th1d) <= TOL_RATE and abs(th2d) <= TOL_RATE)


@njit(**FAST)
def settled_from(states):
    """Index of the first row from which every row to the end is balanced (:func:`is_balanced`):
    0 if all are, ``len(states)`` if the last one is not. One compiled pass over an (n, 6)
    array, for :func:`dipc.metrics.settling_time`."""
    i = states.shape[0]
    while i > 0 and is_balanced(states[i - 1, 0], states[i - 1, 1], states[i - 1, 2],
                                states[i - 1, 3], states[i - 1, 4], states[i - 1, 5]):
        i -= 1
    return i


@njit(**INLINE)
def saturate(u, lim):
    if u > lim:
        return lim
    if u < -lim:
        return -lim
    return u


@njit(**INLINE)
def _record(out_t, out_s, out_u, out_m, i, t, x, xd, th1, th1d, th2, th2d, u1, u2, mode):
    """Write sample ``i`` of the record."""
    out_t[i] = t
    out_s[i, 0] = x
    out_s[i, 1] = xd
    out_s[i, 2] = th1
    out_s[i, 3] = th1d
    out_s[i, 4] = th2
    out_s[i, 5] = th2d
    out_u[i, 0] = u1
    out_u[i, 1] = u2
    out_m[i] = mode


@njit(**FAST)
def run_supervised(p_plant, p_ctrl, cfg, K, P, cs, s0, n_steps, dt, substeps, u1_max, u2_max,
                   rail, th1_lo, th1_hi, noise, delay, record_every, out_t, out_s, out_u, out_m,
                   metrics):
    """The closed loop of plant and supervisor, sampled every ``dt`` with a zero-order hold.

    ``noise`` is an (n_steps + 1, 6) array added to the (delayed by ``delay`` samples)
    measurement, or an array with zero rows for none. Every ``record_every``-th sample is written
    to ``out_*`` (which may have zero rows to record nothing). Returns the number of recorded rows;
    per-run metrics go to ``metrics`` (layout MX_*). ``MX_WORK`` is the energy the actuators
    spend, Σ over hold intervals of |u1·Δx| + |u2·Δθ1| (``metrics.energy_spent``).
    """
    h = dt / substeps
    hist = np.empty((delay + 1, 6))
    x, xd, th1, th1d, th2, th2d = s0[0], s0[1], s0[2], s0[3], s0[4], s0[5]
    use_noise = noise.shape[0] > 0
    rec = out_t.shape[0] > 0
    mx_u1 = 0.0
    mx_u2 = 0.0
    mx_x = 0.0
    mx_x_before = 0.0
    work = 0.0
    reason = R_DURATION
    nrec = 0
    t = 0.0
    k = 0
    while True:
        t = k * dt
        slot = k % (delay + 1) if delay > 0 else 0
        hist[slot, 0] = x
        hist[slot, 1] = xd
        hist[slot, 2] = th1
        hist[slot, 3] = th1d
        hist[slot, 4] = th2
        hist[slot, 5] = th2d
        j = (k - delay) % (delay + 1) if (delay > 0 and k >= delay) else 0
        m0, m1, m2, m3, m4, m5 = hist[j, 0], hist[j, 1], hist[j, 2], hist[j, 3], hist[j, 4], hist[j, 5]
        if use_noise:
            m0 += noise[k, 0]
            m1 += noise[k, 1]
            m2 += noise[k, 2]
            m3 += noise[k, 3]
            m4 += noise[k, 4]
            m5 += noise[k, 5]
        ax = abs(x)
        if ax > mx_x:
            mx_x = ax
        was_balance = cs[cc.S_MODE] == cc.BALANCE
        u1, u2 = cc.supervisor_step(p_ctrl, cfg, K, P, cs, t, m0, m1, m2, m3, m4, m5)
        if cs[cc.S_MODE] == cc.BALANCE and not was_balance:
            mx_x_before = mx_x
        u1 = saturate(u1, u1_max)
        u2 = saturate(u2, u2_max)
        if not (math.isfinite(u1) and math.isfinite(u2)):
            reason = R_NON_FINITE
        if rec and (record_every == 1 or k % record_every == 0) and nrec < out_t.shape[0]:
            _record(out_t, out_s, out_u, out_m, nrec, t, x, xd, th1, th1d, th2, th2d, u1, u2,
                    cs[cc.S_MODE])
            nrec += 1
        if abs(u1) > mx_u1:
            mx_u1 = abs(u1)
        if abs(u2) > mx_u2:
            mx_u2 = abs(u2)
        if k >= n_steps or reason != R_DURATION:
            break
        x_old, th1_old = x, th1
        x, xd, th1, th1d, th2, th2d = integrate_hold(p_plant, x, xd, th1, th1d, th2, th2d,
                                                     u1, u2, h, substeps)
        work += abs(u1 * (x - x_old)) + abs(u2 * (th1 - th1_old))
        k += 1
        reason = check_limits(x, xd, th1, th1d, th2, th2d, rail, th1_lo, th1_hi)
        if reason != R_DURATION:
            t = k * dt
            if abs(x) > mx_x:
                mx_x = abs(x)
            if rec and nrec < out_t.shape[0]:
                _record(out_t, out_s, out_u, out_m, nrec, t, x, xd, th1, th1d, th2, th2d,
                        math.nan, math.nan, cs[cc.S_MODE])
                nrec += 1
            break
    if cs[cc.S_MODE] != cc.BALANCE:
        mx_x_before = mx_x
    metrics[MX_U1] = mx_u1
    metrics[MX_U2] = mx_u2
    metrics[MX_X] = mx_x
    metrics[MX_X_BEFORE] = mx_x_before
    metrics[MX_T_PUMP_END] = cs[cc.S_T_PUMP_END]
    metrics[MX_T_BALANCE] = cs[cc.S_T_BALANCE] if cs[cc.S_MODE] == cc.BALANCE else math.nan
    metrics[MX_MANEUVERS] = cs[cc.S_MANEUVERS]
    metrics[MX_DRAINS] = cs[cc.S_DRAINS]
    ok = reason == R_DURATION and is_balanced(x, xd, th1, th1d, th2, th2d)
    metrics[MX_SUCCESS] = 1.0 if ok else 0.0
    metrics[MX_REASON] = reason
    metrics[MX_T_END] = t
    metrics[MX_N_LOST] = cs[cc.S_N_LOST]
    metrics[MX_F0] = x
    metrics[MX_F1] = xd
    metrics[MX_F2] = th1
    metrics[MX_F3] = th1d
    metrics[MX_F4] = th2
    metrics[MX_F5] = th2d
    metrics[MX_WORK] = work
    return nrec
