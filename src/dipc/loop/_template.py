"""The one closed loop, as a template: every (plant, controller) pair runs this source.

This file is not imported to run anything. :mod:`dipc.loop` renders it for a pair by replacing
the block between the ``BINDINGS`` markers with imports of that pair's kernels, writes the text
to a module of its own in the loop cache and imports it, so numba compiles (and caches on disk)
one loop per pair with the kernels as module globals: plain calls it can inline. (A loop taking
the kernels as arguments, or a closure over them, is never served from numba's cache in a new
process: seconds of compiling per CLI call.)

What a pair supplies (see ``docs/architecture.md``):

* plant: ``N_STATE``, ``N_INPUT`` (constants), ``param_tuple(a)``, ``state_tuple(a)``, ``input_tuple(a)`` (arrays → tuples of floats,
  so the integrator runs on registers), ``store_input(a, u)`` (tuple → array, unrolled) and
  ``rk4_step(pt, s, u, h) -> s`` (tuples);
* controller: ``ctrl_prepare(cfg) -> ctx`` (a tuple, once per run: views into the packed
  configuration), ``ctrl_reset(mem, *ctx)`` and ``ctrl_step(t, y, mem, *ctx) -> u`` (``y`` the
  measured state and ``u`` the inputs as tuples of floats; its mode, if it has modes, in
  ``mem[mode_slot]``). The loop unpacks ``ctx`` once, before its first sample: taking items out
  of a tuple of arrays every sample, or a wrapper kernel between the loop and the controller,
  costs reference counting on every array passed (each 1.5× the whole loop's time).

Saturation, the state box (rail, joint limits), measurement delay and noise, the rig's sensors,
estimator, actuators and friction (:mod:`dipc.rig`), recording and the metrics every run
reports live here, once.
"""

import math

import numpy as np

from dipc._util.jit import njit, prange
from dipc._util.scalar import FAST, wrap_angle
from dipc.loop._estimator import estimate, push_command
from dipc.sim.rig import RC_DC, RC_DM, RC_FRICTION, RC_HEAD, RC_LAG, RC_ON, RC_QUANT

# BINDINGS
from dipc.plants.dipc.kernels import N_INPUT, N_STATE, friction_tuple, input_tuple, param_tuple, rk4_step, rk4_step_friction, state_tuple, store_input
from dipc.controllers._albahkali_kernels import prepare as ctrl_prepare
from dipc.controllers._albahkali_kernels import reset as ctrl_reset
from dipc.controllers._albahkali_kernels import step as ctrl_step
# END BINDINGS

# scalar metrics (index into ``scal``); the stop reasons are dipc.loop.REASONS
SC_SUCCESS, SC_REASON, SC_T_END, SC_T_CATCH, SC_WORK = range(5)
N_SCALARS = 5
R_DURATION, R_NON_FINITE, R_STOPPED = 0, 1, 6
BIG = np.finfo(np.float64).max
#: the rig's code path (dipc.rig). dipc.loop renders the loop twice per pair, with it (True) and
#: without it (False): numba prunes every ``RIG_PATH and …`` branch on a False global before it
#: types the function, so a run without a rig neither compiles the estimator, the friction
#: integrator and the actuators nor pays for them per sample (9 % of the instructions of the
#: paper's run when they were always there).
RIG_PATH = True


@njit(**FAST)
def _settled(s, target, tol, angle):
    """Every state within its tolerance of the target (angle errors wrapped to (−π, π])."""
    for j in range(target.shape[0]):
        e = s[j] - target[j]
        if angle[j]:
            e = wrap_angle(e)
        if abs(e) > tol[j]:
            return False
    return True


@njit(**FAST)
def run(p, cfg, mem, s0, n_steps, dt, substeps, u_max, lo, hi, why, target, tol, angle, act,
        mode_slot, catch_mode, stop_slot, cslots, noise, delay, rc, pe, unoise, pushes,
        record_every, out_t, out_s, out_u, out_m, peak_u, peak_s, peak_before, final, scal,
        cmetrics):
    """One run: plant and controller sampled every ``dt`` with a zero-order hold.

    The controller sees the state delayed by ``delay`` samples plus ``noise[k]`` (an
    (n_steps + 1, n) array, or zero rows for none); its inputs are saturated at ``u_max`` and
    held over ``substeps`` RK4 steps. A state outside ``[lo, hi]`` (entry j) ends the run with
    reason ``why[j]``; a controller that sets ``mem[stop_slot]`` ends it with R_STOPPED (after
    that sample). Every ``record_every``-th sample goes to ``out_*`` (zero rows: none).
    ``rc`` is the rig's configuration (:meth:`dipc.rig.Rig.config`; ``rc[RC_ON] == 0``: no
    rig), ``pe`` the estimator's model parameters, ``unoise`` the actuators' noise (an
    (n_steps + 1, m) array, or zero rows): with a rig the controller sees the estimate of the
    encoders' state, its command acts ``compute_delay`` samples later through the actuators'
    lag (its output limited to ``u_max``, as the command is) plus that noise, and the plant has the rig's friction; the record keeps the commands.
    ``pushes`` (rows sorted by their first entry, a sample index; zero rows: none) kick the
    state by the row's other n entries just before that sample is measured.
    Returns the number of recorded rows. Metrics: ``peak_u``/``peak_s`` (largest |u|, |s|),
    ``peak_before`` (|s| up to the first entry into ``catch_mode``), ``final`` state,
    ``scal`` (SC_*; success = the run lasted and ended within ``tol`` of ``target``),
    ``cmetrics`` (the controller's memory slots ``cslots`` at the end). ``SC_WORK`` is the
    actuators' work Σ |u_i · Δq_i| over hold intervals, q_i the state entry ``act[i]``.
    """
    # the plant's sizes are module constants: numba compiles them in, so the loops over the
    # entries unroll (8 % of the DIPC's whole loop, against sizes read from the arrays)
    n = N_STATE
    m = N_INPUT
    pt = param_tuple(p)
    CTX = ctrl_prepare(cfg)  # noqa: F841 (the rendered loop unpacks it)
    h = dt / substeps
    hist = np.empty((delay + 1, n))
    y = np.empty(n)
    u = np.zeros(m)
    s = state_tuple(s0)  # the state as a tuple of floats: registers, in the integrator too
    rig = RIG_PATH and rc[RC_ON] > 0.0
    measured = delay > 0 or noise.shape[0] > 0 or rig
    use_noise = noise.shape[0] > 0
    # the rig (all unused without one): estimator memory, its model, the actuators' state
    nq = n // 2
    quant = rig and rc[RC_QUANT] > 0.0
    lagged = rig and rc[RC_LAG] > 0.0
    rubbing = rig and rc[RC_FRICTION] > 0.0
    dcomp = int(rc[RC_DC]) if rig else 0
    ring = int(rc[RC_DM]) + dcomp + 1 if rig else 1   # the command ring's length
    use_unoise = unoise.shape[0] > 0
    em = np.zeros(2 + n + nq + ring * m if rig else 1)
    ubuf = np.zeros(m)
    ua = np.zeros(m)
    ul = np.zeros(m)
    yest = np.empty(n)
    pte = param_tuple(pe) if rig else pt
    res = rc[RC_HEAD:RC_HEAD + nq]
    lag_k = rc[RC_HEAD + 3 * nq:RC_HEAD + 3 * nq + m]
    ft = friction_tuple(rc[RC_HEAD + 3 * nq + m:RC_HEAD + 5 * nq + m]) if rig else friction_tuple(
        np.zeros(2 * nq))
    rec = out_t.shape[0] > 0
    # the box with its infinite bounds made the largest finite floats, as registers: one test
    # per entry on every sample (false for NaN and ±inf too); the reason only on the way out
    blo = state_tuple(np.maximum(lo, -BIG))
    bhi = state_tuple(np.minimum(hi, BIG))
    # a run that records every sample (dipc.simulate): its peaks and work are read off the
    # record after the loop, in one pass, instead of on every sample
    whole = rec and record_every == 1 and out_t.shape[0] >= n_steps + 2 and not rig
    for i in range(m):
        peak_u[i] = 0.0
    for j in range(n):
        peak_s[j] = 0.0
        peak_before[j] = 0.0
    caught = False
    k_catch = 0
    t_catch = math.nan
    work = 0.0
    reason = R_DURATION
    nrec = 0
    t = 0.0
    k = 0
    ip = 0
    n_push = pushes.shape[0]
    kicked = np.empty(n)
    while True:
        t = k * dt
        while ip < n_push and pushes[ip, 0] <= k:   # a push: the state jumps
            if pushes[ip, 0] == k:
                for j in range(n):
                    kicked[j] = s[j] + pushes[ip, 1 + j]
                s = state_tuple(kicked)
            ip += 1
        if measured:  # the controller sees the state of ``delay`` samples ago, plus noise
            slot = k % (delay + 1) if delay > 0 else 0
            for j in range(n):
                hist[slot, j] = s[j]
            r = (k - delay) % (delay + 1) if (delay > 0 and k >= delay) else 0
            for j in range(n):
                y[j] = hist[r, j]
                if use_noise:
                    y[j] += noise[k, j]
            if RIG_PATH and rig:
                if quant:  # encoders: each position rounded to its count
                    for c in range(nq):
                        if res[c] > 0.0:
                            y[2 * c] = res[c] * math.floor(y[2 * c] / res[c] + 0.5)
                estimate(k, y, yest, rc, em, pte, ubuf, rk4_step, state_tuple, input_tuple)
                yt = state_tuple(yest)
            else:
                yt = state_tuple(y)
        else:
            yt = s
        if not whole:
            for j in range(n):
                a = abs(s[j])
                if a > peak_s[j]:
                    peak_s[j] = a
        store_input(u, ctrl_step(t, yt, mem, *CTX))
        mode = int(mem[mode_slot]) if mode_slot >= 0 else 0
        if mode == catch_mode and not caught:
            caught = True
            t_catch = t
            k_catch = k
            if not whole:
                for j in range(n):
                    peak_before[j] = peak_s[j]
        elif mode != catch_mode and caught:
            caught = False
            t_catch = math.nan
        for i in range(m):
            v = u[i]
            if v > u_max[i]:
                v = u_max[i]
            elif v < -u_max[i]:
                v = -u_max[i]
            if not math.isfinite(v):
                reason = R_NON_FINITE
            u[i] = v
        if RIG_PATH and rig:
            push_command(em, rc, k, input_tuple(u), n)
        if rec and (record_every == 1 or k % record_every == 0) and nrec < out_t.shape[0]:
            out_t[nrec] = t
            for j in range(n):
                out_s[nrec, j] = s[j]
            for i in range(m):
                out_u[nrec, i] = u[i]
            out_m[nrec] = mode
            nrec += 1
        if not whole:
            for i in range(m):
                if abs(u[i]) > peak_u[i]:
                    peak_u[i] = abs(u[i])
        if stop_slot >= 0 and mem[stop_slot] != 0.0 and reason == R_DURATION:
            reason = R_STOPPED
        if k >= n_steps or reason != R_DURATION:
            break
        old = s
        if RIG_PATH and rig:  # the command of ``compute_delay`` samples ago, through the actuators
            j = k - dcomp
            for i in range(m):
                ubuf[i] = em[2 + n + nq + (j % ring) * m + i] if j >= 0 else 0.0
            w = 0.0
            for _ in range(substeps):
                for i in range(m):
                    if lagged:   # the filtered torque, limited as the command is
                        ul[i] = min(max(ul[i] + lag_k[i] * (ubuf[i] - ul[i]), -u_max[i]), u_max[i])
                    else:
                        ul[i] = ubuf[i]
                    ua[i] = ul[i] + unoise[k, i] if use_unoise else ul[i]
                ut = input_tuple(ua)
                before = s
                if rubbing:
                    s = rk4_step_friction(pt, s, ut, ft, h)
                else:
                    s = rk4_step(pt, s, ut, h)
                for i in range(m):
                    w += abs(ua[i] * (s[act[i]] - before[act[i]]))
            work += w
        else:
            ut = input_tuple(u)
            for _ in range(substeps):
                s = rk4_step(pt, s, ut, h)
        if not whole and not rig:
            w = 0.0
            for i in range(m):
                w += abs(u[i] * (s[act[i]] - old[act[i]]))
            work += w
        k += 1
        # the state box, written out here: a call that passes arrays costs their reference
        # counts every sample
        inside = True
        for j in range(n):
            inside &= (s[j] >= blo[j]) & (s[j] <= bhi[j])
        if inside:
            continue
        for j in range(n):
            if not math.isfinite(s[j]):
                reason = R_NON_FINITE
        if reason == R_DURATION:
            for j in range(n):
                if s[j] > hi[j] or s[j] < lo[j]:
                    reason = why[j]
                    break
        if reason != R_DURATION:
            t = k * dt
            if not whole:
                for j in range(n):
                    if abs(s[j]) > peak_s[j]:
                        peak_s[j] = abs(s[j])
            if rec and nrec < out_t.shape[0]:
                out_t[nrec] = t
                for j in range(n):
                    out_s[nrec, j] = s[j]
                for i in range(m):
                    out_u[nrec, i] = math.nan
                out_m[nrec] = mode
                nrec += 1
            break
    if whole:  # the peaks and the work of a run recorded sample by sample, from its record
        last = k_catch if caught else nrec - 1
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
        for r in range(nrec - 1):
            w = 0.0
            for i in range(m):
                w += abs(out_u[r, i] * (out_s[r + 1, act[i]] - out_s[r, act[i]]))
            work += w
    elif not caught:
        for j in range(n):
            peak_before[j] = peak_s[j]
    for j in range(n):
        final[j] = s[j]
    ok = reason == R_DURATION and _settled(final, target, tol, angle)
    scal[SC_SUCCESS] = 1.0 if ok else 0.0
    scal[SC_REASON] = reason
    scal[SC_T_END] = t
    scal[SC_T_CATCH] = t_catch
    scal[SC_WORK] = work
    for i in range(cslots.shape[0]):
        cmetrics[i] = mem[cslots[i]]
    return nrec


@njit(parallel=True, **FAST)
def run_batch(p, cfg, mem_size, s0, n_steps, dt, substeps, u_max, lo, hi, why, target, tol,
              angle, act, mode_slot, catch_mode, stop_slot, cslots, noise_std, seeds, delay,
              rc, pe, unoise_std, pushes, record_every,
              out_t, out_s, out_u, out_m, peak_u, peak_s, peak_before, final, scal, cmetrics):
    """:func:`run` for every row of ``s0``, spread over the cores; per-run rows of everything.

    Each run's noise is drawn from numba's per-thread generator seeded with ``seeds[i]`` (so a
    run is reproducible whatever thread runs it): ``noise_std[i, j]`` times a standard normal,
    sample by sample, entry by entry; then the actuators' noise, ``unoise_std[i, k]`` times a
    standard normal, from the same generator. ``rc`` and ``pe`` have a row per run (the rig's
    configuration and the estimator's model); ``pushes`` a (runs, P, 1 + n) array of each
    run's pushes (rows with a negative sample index: none).
    """
    n = N_STATE
    for i in prange(s0.shape[0]):
        # private copies: slices of the shared batch arrays would share one reference count
        # across threads (an atomic counter bouncing between cores) every sample
        pl = p[i].copy()
        cf = cfg[i].copy()
        um = u_max[i].copy()
        lo_i = lo[i].copy()
        hi_i = hi[i].copy()
        mem = np.empty(mem_size)
        ctrl_reset(mem, *ctrl_prepare(cf))
        any_noise = False
        for j in range(n):
            if noise_std[i, j] > 0.0:
                any_noise = True
        any_unoise = False
        for j in range(N_INPUT):
            if unoise_std[i, j] > 0.0:
                any_unoise = True
        if any_noise or any_unoise:
            np.random.seed(seeds[i])  # noqa: NPY002
        if any_noise:
            noise = np.empty((n_steps[i] + 1, n))
            for k in range(n_steps[i] + 1):
                for j in range(n):
                    noise[k, j] = np.random.standard_normal() * noise_std[i, j]  # noqa: NPY002
        else:
            noise = np.zeros((0, n))
        if any_unoise:
            unoise = np.empty((n_steps[i] + 1, N_INPUT))
            for k in range(n_steps[i] + 1):
                for j in range(N_INPUT):
                    unoise[k, j] = np.random.standard_normal() * unoise_std[i, j]  # noqa: NPY002
        else:
            unoise = np.zeros((0, N_INPUT))
        run(pl, cf, mem, s0[i], n_steps[i], dt[i], substeps[i], um, lo_i, hi_i, why, target,
            tol, angle, act, mode_slot, catch_mode, stop_slot, cslots, noise, delay[i],
            rc[i].copy(), pe[i].copy(), unoise, pushes[i].copy(), record_every,
            out_t[i], out_s[i], out_u[i], out_m[i], peak_u[i], peak_s[i], peak_before[i],
            final[i], scal[i], cmetrics[i])
