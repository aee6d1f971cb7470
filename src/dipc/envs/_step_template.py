"""The environments' step, as a template: every plant's environments run this source.

Not imported to run anything. :mod:`dipc.envs.kernels` renders it for a plant the way
:mod:`dipc.loop` renders the closed loop: the block between the ``BINDINGS`` markers becomes
imports of that plant's kernels (``rk4_step`` above all: the environments integrate with the
plant's own RK4, they derive no physics), the text goes to a module of its own in the loop cache,
and numba compiles and caches ``step_rows`` and ``step_batch`` once.

One row is one environment: its state, its action, its sensor history. A step holds the scaled
action over ``substeps`` RK4 steps (a zero-order hold, as :func:`dipc.simulate` does), then
writes the observation, the reward, the termination flag and whether the state is balanced.
The row's stages are the closed loop's where they are the same (``dipc/loop/_stages.py``:
:func:`hold` integrates, :func:`settled` is the balance test): scale the action, integrate,
the box and tilt check, balanced, reward, observe.
"""

import math

from dipc._util.jit import njit, prange
from dipc._util.scalar import FAST, INLINE, sincos, wrap_angle
from dipc.loop._stages import hold, settled

# BINDINGS
from dipc.plants.dipc.kernels import N_INPUT, N_STATE, rk4_step
@njit(**INLINE)
def row_state(a, i):
    return (a[i, 0], a[i, 1], a[i, 2], a[i, 3], a[i, 4], a[i, 5],)

@njit(**INLINE)
def row_input(a, i):
    return (a[i, 0], a[i, 1],)

@njit(**INLINE)
def row_params(a, i):
    return (a[i, 0], a[i, 1], a[i, 2], a[i, 3], a[i, 4], a[i, 5], a[i, 6], a[i, 7], a[i, 8], a[i, 9], a[i, 10],)

# END BINDINGS

N_Q = N_STATE // 2


@njit(**INLINE)
def _act(i, advance, a, u_max, u_out):
    """Row ``i``'s action clipped to [−1, 1] (zero for a row only observed) times ``u_max``
    into ``u_out``; Σ of the clipped action's squares."""
    ctrl = 0.0
    for c in range(N_INPUT):
        v = a[i, c]
        if v > 1.0:
            v = 1.0
        elif v < -1.0:
            v = -1.0
        if not advance:
            v = 0.0
        ctrl += v * v
        u_out[i, c] = v * u_max[c]
    return ctrl


@njit(**INLINE)
def _terminated(i, s, lo, hi, angle, max_tilt):
    """Not finite, outside the box (the rail), or — a balance task — a link tilted more than
    ``max_tilt`` from upright (``inf``: no such limit)."""
    term = False
    for j in range(N_STATE):
        if not math.isfinite(s[i, j]):
            term = True
        elif s[i, j] > hi[j] or s[i, j] < lo[j]:
            term = True
    if max_tilt < math.inf:
        phi = 0.0
        for q in range(N_Q):
            if angle[2 * q]:
                phi += s[i, 2 * q]
                if abs(wrap_angle(phi - 0.5 * math.pi)) > max_tilt:
                    term = True
    return term


@njit(**INLINE)
def _reward(i, s, scales, angle, ctrl, direct, obs):
    """reward = upright · centred · small control · small velocity, each factor in [0, 1];
    sin φk, cos φk of each link's absolute angle φk = θ1 + … + θk by the angle-sum identities.
    A ``direct`` sensor (no delay, no noise) shows the state itself: its observation is written
    here (the sines and cosines computed once)."""
    up = 0.0
    links = 0
    sp, cp = 0.0, 1.0
    rate2 = 0.0
    centred = 1.0
    o = 0
    for q in range(N_Q):
        if angle[2 * q]:
            sq, cq = sincos(s[i, 2 * q])
            sp, cp = sp * cq + cp * sq, cp * cq - sp * sq
            up += 0.5 * (1.0 + sp)
            links += 1
            w = s[i, 2 * q + 1] / scales[1]
            rate2 += w * w
            if direct:
                obs[i, o] = sq
                obs[i, o + 1] = cq
            o += 2
        else:
            c = s[i, 2 * q] / scales[0]
            c = 1.0 - c * c
            centred *= 0.5 * (1.0 + (c if c > 0.0 else 0.0))
            if direct:
                obs[i, o] = s[i, 2 * q]
            o += 1
    if direct:
        for q in range(N_Q):
            obs[i, o + q] = s[i, 2 * q + 1]
    up /= links
    small_u = (4.0 + (1.0 - ctrl / N_INPUT)) / 5.0
    small_v = 0.5 * (1.0 + 1.0 / (1.0 + rate2))
    return up * centred * small_u * small_v


@njit(**INLINE)
def _observe(i, s, hist, delay, kk, noise, angle, obs):
    """The sensor: the state of ``delay`` samples ago plus noise (before ``delay`` samples
    have passed, the start: slot 0), as (sin, cos) of each angle, each position, then the
    rates."""
    d1 = delay + 1
    slot = kk % d1
    for j in range(N_STATE):
        hist[i, slot, j] = s[i, j]
    r = (kk - delay) % d1 if kk >= delay else 0
    noisy = noise.shape[1] > 0
    o = 0
    for q in range(N_Q):
        y = hist[i, r, 2 * q]
        if noisy:
            y += noise[i, 2 * q]
        if angle[2 * q]:
            sy, cy = sincos(y)
            obs[i, o] = sy
            obs[i, o + 1] = cy
            o += 2
        else:
            obs[i, o] = y
            o += 1
    for q in range(N_Q):
        y = hist[i, r, 2 * q + 1]
        if noisy:
            y += noise[i, 2 * q + 1]
        obs[i, o] = y
        o += 1


@njit(inline="always", **FAST)
def _row(i, advance, pt, s, a, u_max, substeps, h, lo, hi, target, tol, angle, scales, noise,
         hist, delay, k, obs, u_out):
    """Advance row ``i`` (``advance``) or only observe it (a reset); returns (reward,
    terminated, balanced).

    Every argument is the whole batch, indexed here: a slice per row would cost an atomic
    reference count on the shared array, per row and step, which threads fight over (it made
    the parallel step 10x slower than the serial one); the arrays are passed one by one, not
    as blocks (tuples): tried, the parallel step (``prange``) then left the rows' done flags
    and outputs wrong, the serial one did not (a numba limitation not pinned down). ``s`` (the states) is updated in place;
    ``u_out`` gets the inputs applied (the action clipped to [−1, 1] times ``u_max``); ``hist``
    is the sensor's ring of ``delay + 1`` states and ``k`` the sample index after this call
    (the observation is the state of sample ``k − delay`` plus ``noise``, zero rows for none).
    ``scales`` = (cart scale [m], rate scale [rad/s]) of the reward and the largest tilt of
    any link from upright [rad] (``inf``: none).
    """
    ctrl = _act(i, advance, a, u_max, u_out)
    if advance:
        st = hold(pt, row_state(s, i), row_input(u_out, i), h, substeps, rk4_step)
        for j in range(N_STATE):
            s[i, j] = st[j]
    term = _terminated(i, s, lo, hi, angle, scales[2])
    bal = not term and settled(row_state(s, i), target, tol, angle)
    direct = delay == 0 and noise.shape[1] == 0
    reward = _reward(i, s, scales, angle, ctrl, direct, obs)
    if term or not math.isfinite(reward):
        reward = 0.0  # the step that leaves the rail (or the finite numbers) earns nothing
    if not direct:
        _observe(i, s, hist, delay, k[i], noise, angle, obs)
    return reward, term, bal


@njit(inline="always", **FAST)
def _step(i, pt, s, a, u_max, substeps, h, lo, hi, target, tol, angle, scales, noise, hist,
          delay, k, max_steps, done, obs, reward, term, trunc, success, u_out):
    """One row of a step: a row whose episode ended at the previous step (``done[i]``, its new
    start already in ``s[i]``, ``k[i] = 0``) is only observed, with reward 0 (the autoreset);
    any other is advanced. ``done[i]`` becomes whether this step ended its episode."""
    advance = not done[i]
    if advance:
        k[i] += 1
    r, te, bal = _row(i, advance, pt, s, a, u_max, substeps, h, lo, hi, target, tol, angle,
                      scales, noise, hist, delay, k, obs, u_out)
    tr = advance and not te and k[i] >= max_steps
    te = advance and te
    reward[i] = r if advance else 0.0
    term[i] = te
    trunc[i] = tr
    success[i] = bal
    done[i] = te or tr


@njit(**FAST)
def _finite(a):
    for i in range(a.shape[0]):
        for c in range(a.shape[1]):
            if not math.isfinite(a[i, c]):
                return False
    return True


@njit(**FAST)
def step_rows(p, s, a, u_max, substeps, h, lo, hi, target, tol, angle, scales, noise, hist,
              delay, k, max_steps, done, obs, reward, term, trunc, success, u_out):
    """:func:`_step` for every row, one after the other (the single environment: one row).
    Returns how many episodes ended, or −1 (nothing done) when an action is not finite."""
    if not _finite(a):
        return -1
    pt = row_params(p, 0)  # one plant for every row: its constants are computed once
    for i in range(s.shape[0]):
        _step(i, pt, s, a, u_max, substeps, h, lo, hi, target, tol, angle, scales, noise, hist,
              delay, k, max_steps, done, obs, reward, term, trunc, success, u_out)
    ended = 0
    for i in range(s.shape[0]):
        ended += done[i]
    return ended


@njit(parallel=True, **FAST)
def step_batch(p, s, a, u_max, substeps, h, lo, hi, target, tol, angle, scales, noise, hist,
               delay, k, max_steps, done, obs, reward, term, trunc, success, u_out):
    """:func:`step_rows` with the rows spread over the cores (the vector environment)."""
    if not _finite(a):
        return -1
    pt = row_params(p, 0)
    for i in prange(s.shape[0]):
        _step(i, pt, s, a, u_max, substeps, h, lo, hi, target, tol, angle, scales, noise, hist,
              delay, k, max_steps, done, obs, reward, term, trunc, success, u_out)
    ended = 0
    for i in range(s.shape[0]):
        ended += done[i]
    return ended
