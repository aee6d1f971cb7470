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

import numpy as np

from dipc._util.jit import njit, prange
from dipc._util.scalar import FAST, INLINE, sincos, wrap_angle
from dipc.loop._stages import hold, settled

# BINDINGS
from dipc.plants.dipc.kernels import N_INPUT, N_STATE, rk4_step

# row_state, row_input, row_params: written out here per plant (dipc.envs.kernels._row_tuples)
row_state = row_input = row_params = None
# END BINDINGS

N_Q = N_STATE // 2


#: the rows of ``spec`` (5 × n): the box's lower and upper bounds, the balance target and
#: tolerance, the angle flags (1.0: an angle)
LO, HI, TARGET, TOL, ANGLE = 0, 1, 2, 3, 4
#: the slots of ``knobs``: the step h [s], the reward's cart scale [m] and rate scale
#: [rad/s], the largest tilt of any link from upright [rad] (``inf``: none), the counts
#: substeps, delay (samples), max_steps (stored as floats: exact), then u_max (one per input)
K_H, K_X_SCALE, K_RATE_SCALE, K_MAX_TILT, K_SUBSTEPS, K_DELAY, K_MAX_STEPS, K_U_MAX = range(8)
#: the rows of ``flags`` (4 × rows booleans): the episode ended at the previous step (read,
#: then written for this one), terminated, truncated, balanced
F_DONE, F_TERM, F_TRUNC, F_OK = 0, 1, 2, 3


@njit(**INLINE)
def _act(i, advance, given, knobs, u_out):
    """Row ``i``'s action clipped to [−1, 1] (zero for a row only observed) times u_max
    into ``u_out``; Σ of the clipped action's squares."""
    ctrl = 0.0
    for c in range(N_INPUT):
        v = given[i, c]
        if v > 1.0:
            v = 1.0
        elif v < -1.0:
            v = -1.0
        if not advance:
            v = 0.0
        ctrl += v * v
        u_out[i, c] = v * knobs[K_U_MAX + c]
    return ctrl


@njit(**INLINE)
def _terminated(i, s, spec, max_tilt):
    """Not finite, outside the box (the rail), or — a balance task — a link tilted more than
    ``max_tilt`` from upright (``inf``: no such limit)."""
    term = False
    for j in range(N_STATE):
        if not math.isfinite(s[i, j]):
            term = True
        elif s[i, j] > spec[HI, j] or s[i, j] < spec[LO, j]:
            term = True
    if max_tilt < math.inf:
        phi = 0.0
        for q in range(N_Q):
            if spec[ANGLE, 2 * q]:
                phi += s[i, 2 * q]
                if abs(wrap_angle(phi - 0.5 * math.pi)) > max_tilt:
                    term = True
    return term


@njit(**INLINE)
def _reward(i, s, spec, knobs, ctrl, direct, obs):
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
        if spec[ANGLE, 2 * q]:
            sq, cq = sincos(s[i, 2 * q])
            sp, cp = sp * cq + cp * sq, cp * cq - sp * sq
            up += 0.5 * (1.0 + sp)
            links += 1
            w = s[i, 2 * q + 1] / knobs[K_RATE_SCALE]
            rate2 += w * w
            if direct:
                obs[i, o] = sq
                obs[i, o + 1] = cq
            o += 2
        else:
            c = s[i, 2 * q] / knobs[K_X_SCALE]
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
def _observe(i, s, hist, delay, kk, given, spec, obs):
    """The sensor: the state of ``delay`` samples ago plus the noise (``given``'s columns after
    the actions; before ``delay`` samples have passed, the start: slot 0), as (sin, cos) of
    each angle, each position, then the rates."""
    d1 = delay + 1
    slot = kk % d1
    for j in range(N_STATE):
        hist[i, slot, j] = s[i, j]
    r = (kk - delay) % d1 if kk >= delay else 0
    noisy = given.shape[1] > N_INPUT
    o = 0
    for q in range(N_Q):
        y = hist[i, r, 2 * q]
        if noisy:
            y += given[i, N_INPUT + 2 * q]
        if spec[ANGLE, 2 * q]:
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
            y += given[i, N_INPUT + 2 * q + 1]
        obs[i, o] = y
        o += 1


@njit(inline="always", **FAST)
def _row(i, advance, pt, spec, knobs, s, given, hist, kk, obs, u_out):
    """Advance row ``i`` (``advance``) or only observe it (a reset); returns (reward,
    terminated, balanced).

    Every array is the whole batch (or the setting's ``spec``, ``knobs``), indexed here: a
    slice per row would cost an atomic reference count on the shared array, per row and step,
    which threads fight over (it made the parallel step 10x slower than the serial one); and
    no block is a tuple holding arrays or tuples (numba's parallel loop hands a tuple's items
    to its threads one by one: a tuple of tuples does not compile, and with tuples of arrays
    the parallel step left the rows' flags and outputs wrong, docs/decisions.md). ``pt`` the plant's parameters (a tuple of numbers); ``given`` the
    step's actions (the first N_INPUT columns), then the sensor's noise (no columns: none);
    ``s`` (the states) is updated in place; ``u_out`` gets the inputs applied (the action
    clipped to [−1, 1] times u_max); ``hist`` is the sensor's ring of ``delay + 1`` states and
    ``kk`` the row's sample index after this call (the observation is the state of sample
    ``kk − delay`` plus the noise).
    """
    delay = int(knobs[K_DELAY])
    ctrl = _act(i, advance, given, knobs, u_out)
    if advance:
        st = hold(pt, row_state(s, i), row_input(u_out, i), knobs[K_H], int(knobs[K_SUBSTEPS]),
                  rk4_step)
        for j in range(N_STATE):
            s[i, j] = st[j]
    term = _terminated(i, s, spec, knobs[K_MAX_TILT])
    bal = not term and settled(row_state(s, i), row_state(spec, TARGET), row_state(spec, TOL),
                               row_state(spec, ANGLE))
    direct = delay == 0 and given.shape[1] == N_INPUT
    reward = _reward(i, s, spec, knobs, ctrl, direct, obs)
    if term or not math.isfinite(reward):
        reward = 0.0  # the step that leaves the rail (or the finite numbers) earns nothing
    if not direct:
        _observe(i, s, hist, delay, kk, given, spec, obs)
    return reward, term, bal


@njit(**FAST)
def _step(i, pt, spec, knobs, s, given, hist, k, flags, obs, reward, u_out):
    """One row of a step: a row whose episode ended at the previous step (``flags[F_DONE,
    i]``, its new start already in ``s[i]``, ``k[i] = 0``) is only observed, with reward
    0 (the autoreset); any other is advanced. ``flags[F_DONE, i]`` becomes whether this step
    ended its episode.

    A call, not inlined: ``step_rows`` and ``step_batch`` call this one compiled row, so the
    row's stages (RK4 and all) are compiled once per plant, not once more inside the parallel
    loop (where numba's parfor passes made that copy the costliest compile of the suite)."""
    advance = not flags[F_DONE, i]
    if advance:
        k[i] += 1
    r, te, bal = _row(i, advance, pt, spec, knobs, s, given, hist, k[i], obs, u_out)
    tr = advance and not te and k[i] >= knobs[K_MAX_STEPS]
    te = advance and te
    reward[i] = r if advance else 0.0
    flags[F_TERM, i] = te
    flags[F_TRUNC, i] = tr
    flags[F_OK, i] = bal
    flags[F_DONE, i] = te or tr


@njit(**FAST)
def _finite(given):
    for i in range(given.shape[0]):
        for c in range(N_INPUT):
            if not math.isfinite(given[i, c]):
                return False
    return True


@njit(**INLINE)
def _ended(flags):
    ended = 0
    for i in range(flags.shape[1]):
        ended += flags[F_DONE, i]
    return ended


@njit(**FAST)
def step_rows(p, spec, knobs, s, given, hist, k, flags, obs, reward, u_out):
    """:func:`_step` for every row, one after the other (the single environment: one row).
    ``p`` the simulated plant's parameters (one row: every row simulates the same plant).
    Returns how many episodes ended, or −1 (nothing done) when an action is not finite."""
    if not _finite(given):
        return -1
    pt = row_params(p, 0)  # one plant for every row: its constants are computed once
    for i in range(s.shape[0]):
        _step(i, pt, spec, knobs, s, given, hist, k, flags, obs, reward, u_out)
    return _ended(flags)


@njit(parallel=True, **FAST)
def step_batch(p, spec, knobs, s, given, hist, k, flags, obs, reward, u_out):
    """:func:`step_rows` with the rows spread over the cores (the vector environment)."""
    if not _finite(given):
        return -1
    pt = row_params(p, 0)
    for i in prange(s.shape[0]):   # prange's index is unsigned: as int64, step_rows' _step
        _step(np.int64(i), pt, spec, knobs, s, given, hist, k, flags, obs, reward, u_out)
    return _ended(flags)
