"""The closed loop's stages that need none of a plant's kernels, each a kernel inlined into its
caller at numba's IR level (no call, no reference counting per sample).

The loop (``_template.py``) runs them in this order every sample: :func:`kick` (the pushes),
:func:`sense` and :func:`encoders` (the measurement: delay ring, noise, encoder counts; the
template's ``measure`` adds the estimator), the controller's step, :func:`saturate`, then the
actuation (``_estimator._command`` for the computation delay, :func:`drive` for the actuators'
lag and noise, :func:`disturb` for the external torques, the plant's RK4, :func:`add_work`), :func:`inside` / :func:`left_box` (the state
box) and :func:`record`, :func:`track_peaks`, :func:`note_catch` (the record and the metrics);
:func:`settled` and :func:`finish` after the last sample. The environments' step
(``dipc/envs/_step_template.py``) uses :func:`settled` and :func:`hold` too.

A state or an input that a loop runs over is passed as a tuple of floats: its length is a
constant to numba, so those loops unroll as they do when written out in the loop. A stage that
reads or writes an array inside a branch or a loop ends with :func:`held` of it (see there).
"""

import math

import numpy as np

from dipc._util.jit import HAVE_NUMBA, njit
from dipc._util.scalar import INLINE, wrap_angle
from dipc.sim.rig import RC_HEAD, RC_LAG

# scalar metrics (index into ``scal``); the stop reasons are dipc.loop.REASONS
SC_SUCCESS, SC_REASON, SC_T_END, SC_T_CATCH, SC_WORK = range(5)
N_SCALARS = 5
R_DURATION, R_NON_FINITE, R_STOPPED = 0, 1, 6


def held(arrays):
    """Nothing: a use of the tuple ``arrays`` at the end of an inlined stage. numba takes a
    reference to each array handed to an inlined stage and drops it right after the array's last
    use; when that use is inside a branch or a loop, the drops on the paths out of it cannot be
    paired with the reference taken at the stage's entry, so LLVM's refcount pruning keeps both:
    two calls of numba's refcount helper per array and sample (7 % of the loop's instructions).
    A use after the branches puts the one drop in the stage's last block, where it is pruned.
    Compiled, it is no code at all (typed and lowered below, not a kernel: nothing to compile)."""


if HAVE_NUMBA:
    from numba.core import types
    from numba.extending import lower_builtin, type_callable

    @type_callable(held)
    def _held_type(context):
        def typer(arrays):
            return types.none
        return typer

    @lower_builtin(held, types.Any)
    def _held_code(context, builder, sig, args):
        return context.get_dummy_value()


@njit(**INLINE)
def kick(k, s, pushes, ip, kicked, state_tuple):
    """(state, next push row): the pushes of sample ``k`` added to the state ``s`` (rows sorted
    by their first entry, a sample index; ``kicked`` scratch for the state)."""
    while ip < pushes.shape[0] and pushes[ip, 0] <= k:
        if pushes[ip, 0] == k:
            for j in range(len(s)):
                kicked[j] = s[j] + pushes[ip, 1 + j]
            s = state_tuple(kicked)
        ip += 1
    held((pushes, kicked))
    return s, ip


@njit(**INLINE)
def sense(k, s, hist, y, delay, noise):
    """``y`` = the state of ``delay`` samples ago (the ring ``hist``; before ``delay`` samples
    have passed, the start) plus ``noise[k]`` (zero rows: none)."""
    slot = k % (delay + 1) if delay > 0 else 0
    for j in range(len(s)):
        hist[slot, j] = s[j]
    r = (k - delay) % (delay + 1) if (delay > 0 and k >= delay) else 0
    use_noise = noise.shape[0] > 0
    for j in range(len(s)):
        y[j] = hist[r, j]
        if use_noise:
            y[j] += noise[k, j]
    held((hist, y, noise))


@njit(**INLINE)
def encoders(y, rc, nq):
    """Each position of ``y`` rounded to its encoder's count (the rig's resolutions; 0: none)."""
    for c in range(nq):
        res = rc[RC_HEAD + c]
        if res > 0.0:
            y[2 * c] = res * math.floor(y[2 * c] / res + 0.5)
    held((y, rc))


@njit(**INLINE)
def saturate(u, u_max, m):
    """Each input limited to ±``u_max``; whether all of them are finite."""
    finite = True
    for i in range(m):
        v = u[i]
        if v > u_max[i]:
            v = u_max[i]
        elif v < -u_max[i]:
            v = -u_max[i]
        if not math.isfinite(v):
            finite = False
        u[i] = v
    held((u, u_max))
    return finite


@njit(**INLINE)
def drive(k, ubuf, ul, ua, u_max, unoise, rc, nq):
    """The actuators over one integration step: ``ul`` the command ``ubuf`` through the
    first-order lag (its output limited to ``u_max``, as the command is) or the command itself
    without one, ``ua`` that plus the actuators' noise of sample ``k`` (zero rows: none)."""
    lagged = rc[RC_LAG] > 0.0
    use_unoise = unoise.shape[0] > 0
    for i in range(ubuf.shape[0]):
        if lagged:
            ul[i] = min(max(ul[i] + rc[RC_HEAD + 3 * nq + i] * (ubuf[i] - ul[i]), -u_max[i]),
                        u_max[i])
        else:
            ul[i] = ubuf[i]
        ua[i] = ul[i] + unoise[k, i] if use_unoise else ul[i]
    held((ubuf, ul, ua, u_max, unoise, rc))


@njit(**INLINE)
def disturb(k, ut, dist, ud, input_tuple):
    """The inputs that reach the plant over step ``k``: the actuators' ``ut`` plus row ``k`` of
    the external torques ``dist`` (one column per input, already through the plant's actuation
    B: a passive joint gets none; held over the step; after the limit and the actuators, so not
    limited; beyond its last row, or zero rows: none). ``ud`` scratch for the sum."""
    if k < dist.shape[0]:
        for i in range(len(ut)):
            ud[i] = ut[i] + dist[k, i]
        ut = input_tuple(ud)
    held((dist, ud))
    return ut


@njit(**INLINE)
def hold(pt, s, ut, h, substeps, rk4_step):
    """The state after ``substeps`` RK4 steps of length ``h`` with the input ``ut`` held."""
    for _ in range(substeps):
        s = rk4_step(pt, s, ut, h)
    return s


@njit(**INLINE)
def add_work(w, ut, s, before, act):
    """``w`` plus the actuators' work Σ |u_i · Δq_i| from state ``before`` to ``s``, q_i the
    state entry ``act[i]`` (``act`` a tuple of ints)."""
    for i in range(len(ut)):
        w += abs(ut[i] * (s[act[i]] - before[act[i]]))
    return w


@njit(**INLINE)
def inside(s, blo, bhi):
    """Whether every entry is within the box (bounds as finite floats: false for NaN, ±inf)."""
    ok = True
    for j in range(len(s)):
        ok &= (s[j] >= blo[j]) & (s[j] <= bhi[j])
    return ok


@njit(**INLINE)
def left_box(s, lo, hi, why, reason):
    """The stop reason of a state outside the box: not finite, else ``why`` of the first entry
    beyond its bound (``reason`` if it is not ``R_DURATION`` already)."""
    for j in range(len(s)):
        if not math.isfinite(s[j]):
            reason = R_NON_FINITE
    if reason == R_DURATION:
        for j in range(len(s)):
            if s[j] > hi[j] or s[j] < lo[j]:
                reason = why[j]
                break
    held((lo, hi, why))
    return reason


@njit(**INLINE)
def record(k, t, s, ut, mode, nrec, every, out_t, out_s, out_u, out_m):
    """Sample ``k`` into the record (time, state, inputs, mode) if it is an ``every``-th one
    and there is room; the number of rows recorded. (The arrays one by one: items taken out of
    a tuple of arrays every sample cost their reference counts.)"""
    if (every == 1 or k % every == 0) and nrec < out_t.shape[0]:
        out_t[nrec] = t
        for j in range(len(s)):
            out_s[nrec, j] = s[j]
        for i in range(len(ut)):
            out_u[nrec, i] = ut[i]
        out_m[nrec] = mode
        nrec += 1
    held((out_t, out_s, out_u, out_m))
    return nrec


@njit(**INLINE)
def track_peaks(whole, v, peak):
    """The largest |v_j| so far in ``peak`` (not for a ``whole`` record: read off it at the end)."""
    if not whole:
        for j in range(len(v)):
            a = abs(v[j])
            if a > peak[j]:
                peak[j] = a
    held((peak,))


@njit(**INLINE)
def note_catch(whole, mode, catch_mode, caught, t, k, caught_at, peak_s, peak_before):
    """(caught, (time, sample) of the catch): the first sample in ``catch_mode`` is the catch
    (the peaks up to it copied into ``peak_before``); leaving the mode forgets it."""
    if mode == catch_mode and not caught:
        if not whole:
            for j in range(peak_s.shape[0]):
                peak_before[j] = peak_s[j]
        caught, caught_at = True, (t, k)
    elif mode != catch_mode and caught:
        caught, caught_at = False, (math.nan, 0)
    held((peak_s, peak_before))
    return caught, caught_at


@njit(**INLINE)
def record_metrics(nrec, last, rows, act, peaks, n, m):
    """The work of a run recorded sample by sample, read off its record ``rows`` = (t, states,
    inputs, modes), and its ``peaks`` = (peak_s, peak_u, peak_before) (``last``: the row whose
    peaks are the ones before the catch; ``n``, ``m`` the state's and the inputs' sizes)."""
    _, out_s, out_u, _ = rows
    peak_s, peak_u, peak_before = peaks
    for r in range(nrec):
        for j in range(n):
            a = abs(out_s[r, j])
            if a > peak_s[j]:
                peak_s[j] = a
        for i in range(m):
            a = abs(out_u[r, i])
            if a > peak_u[i]:
                peak_u[i] = a
        if r == last:
            for j in range(n):
                peak_before[j] = peak_s[j]
    work = 0.0
    for r in range(nrec - 1):
        w = 0.0
        for i in range(m):
            w += abs(out_u[r, i] * (out_s[r + 1, act[i]] - out_s[r, act[i]]))
        work += w
    return work


@njit(**INLINE)
def normals(rows, std, cols):
    """A (rows, cols) array of standard normals times ``std[j]`` (numba's generator, by rows)."""
    out = np.empty((rows, cols))
    for k in range(rows):
        for j in range(cols):
            out[k, j] = np.random.standard_normal() * std[j]  # noqa: NPY002
    return out


@njit(**INLINE)
def settled(s, target, tol, angle):
    """Every entry within its tolerance of the target (angle errors wrapped; NaN is not within)."""
    for j in range(len(s)):
        e = s[j] - target[j]
        if angle[j]:
            e = wrap_angle(e)
        if not abs(e) <= tol[j]:
            return False
    return True


@njit(**INLINE)
def finish(s, reason, times, work, spec, final, scal):
    """The run's final state and scalars (SC_*): success = it lasted (``reason`` R_DURATION)
    and ended within ``tol`` of ``target`` (``spec`` = (target, tol, angle flags));
    ``times`` = (end, catch)."""
    target, tol, angle = spec
    for j in range(len(s)):
        final[j] = s[j]
    ok = reason == R_DURATION and settled(s, target, tol, angle)
    scal[SC_SUCCESS] = 1.0 if ok else 0.0
    scal[SC_REASON] = reason
    scal[SC_T_END] = times[0]
    scal[SC_T_CATCH] = times[1]
    scal[SC_WORK] = work
