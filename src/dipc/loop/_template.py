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
reports live here, once, as named stages run every sample: :func:`measure`, the controller's
step, saturate, actuate and integrate (``rig_actuate``, :func:`actuate`), the box check, record
and metrics; each a kernel inlined at numba's IR level, those that need none of the pair's
kernels in ``dipc/loop/_stages.py`` (whose docstring gives each stage's parts in order).
:func:`run` takes its arguments as five blocks (tuples: numba unpacks them once per run):

* ``plant`` = (parameters, start, u_max, lo, hi, why, target, tol, angle flags, actuated entries);
* ``ctrl`` = (packed configuration, memory, mode slot, catch mode, stop slot, metric slots);
* ``rig`` = (noise, delay, rig configuration, estimator's model, actuators' noise, pushes,
  external torques);
* ``sim`` = (samples, dt, substeps, record_every);
* ``outs`` = (t, states, inputs, modes, peak_u, peak_s, peak_before, final, scalars,
  controller metrics).
"""

import math

import numpy as np

from dipc._util.jit import njit
from dipc._util.scalar import FAST, INLINE
from dipc.loop._estimator import push_command
from dipc.loop._rig import rig_stages
from dipc.loop._stages import (  # noqa: F401 (N_SCALARS and SC_*: read off the rendered module)
    N_SCALARS,
    R_DURATION,
    R_NON_FINITE,
    R_STOPPED,
    SC_REASON,
    SC_SUCCESS,
    SC_T_CATCH,
    SC_T_END,
    SC_WORK,
    add_work,
    finish,
    held,
    hold,
    inside,
    kick,
    left_box,
    normals,
    note_catch,
    record,
    record_metrics,
    saturate,
    sense,
    track_peaks,
)
from dipc.sim.rig import RC_DC, RC_DM, RC_HEAD, RC_ON

# BINDINGS
from dipc.plants.dipc.kernels import N_INPUT, N_STATE, friction_tuple, input_tuple, param_tuple, rk4_step, rk4_step_friction, state_tuple, store_input
from dipc.controllers._albahkali_kernels import prepare as ctrl_prepare
from dipc.controllers._albahkali_kernels import reset as ctrl_reset
from dipc.controllers._albahkali_kernels import step as ctrl_step
# END BINDINGS

BIG = np.finfo(np.float64).max
#: the rig's code path (dipc.rig). dipc.loop renders the loop twice per pair, with it (True) and
#: without it (False): numba prunes every ``RIG_PATH and …`` branch on a False global before it
#: types the function, so a run without a rig neither compiles the estimator, the friction
#: integrator and the actuators nor pays for them per sample (9 % of the instructions of the
#: paper's run when they were always there).
RIG_PATH = True
#: the rig's estimator and actuation for this plant: compiled once per plant in a module of
#: their own (``_rig_template.py``) and called, not inlined, by every controller's rig loop on
#: the plant (inlined, each rig loop compiled them again: most of its compile)
rig_measure, rig_actuate = rig_stages(rk4_step, rk4_step_friction, state_tuple, input_tuple)


@njit(**INLINE)
def workspace(delay, rc, rig):
    """The run's scratch: (delay ring, measurement, inputs, estimate, pushed state, estimator's
    memory, (delayed command, actuators' lagged, applied inputs, those plus external torques))."""
    n, m = N_STATE, N_INPUT
    ring = int(rc[RC_DM]) + int(rc[RC_DC]) + 1 if rig else 1   # the command ring's length
    return (np.empty((delay + 1, n)), np.empty(n), np.zeros(m), np.empty(n), np.empty(n),
            np.zeros(2 + n + n // 2 + ring * m if rig else 1),
            (np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m)))


@njit(**INLINE)
def dynamics(p, rc, rig, h, substeps):
    """(the plant's parameters, the rig's friction, step, substeps): registers in the integrator."""
    nq, m = N_STATE // 2, N_INPUT
    ft = friction_tuple(rc[RC_HEAD + 3 * nq + m:RC_HEAD + 5 * nq + m]) if rig else friction_tuple(
        np.zeros(2 * nq))
    return param_tuple(p), ft, h, substeps


@njit(**INLINE)
def measure(k, s, hist, y, delay, noise, rig, rc, em, pte, ubuf, yest):
    """Measure: what the controller sees at sample ``k`` (a tuple): the state of ``delay``
    samples ago plus noise; with the rig, each position rounded to its encoder's count and the
    state made by the rig's estimator (``pte`` its model)."""
    sense(k, s, hist, y, delay, noise)
    if RIG_PATH and rig:
        # np.int64(k): numba types the first sample's index as the literal 0 before it unifies
        # it with the loop's int64, and a called (not inlined) kernel is compiled for both
        yt = rig_measure(np.int64(k), y, yest, rc, em, pte, ubuf)
    else:
        yt = state_tuple(y)
    held((hist, y, noise, rc, em, ubuf, yest))
    return yt


@njit(**INLINE)
def actuate(whole, s, dyn, u, act, work):
    """Actuate and integrate without a rig: ``u`` held over the substeps; (state, work so far;
    a ``whole`` record's work is read off it at the end)."""
    pt, _, h, substeps = dyn
    ut = input_tuple(u)
    after = hold(pt, s, ut, h, substeps, rk4_step)
    if not whole:
        work += add_work(0.0, ut, after, s, act)
    return after, work


@njit(**INLINE)
def plan(delay, noise, rig, sim, out_t):
    """(measured: the controller sees something else than the state; whole: the run records
    every sample (dipc.simulate), so its peaks and work are read off the record after the loop,
    in one pass, instead of on every sample)."""
    n_steps, _, _, every = sim
    return (delay > 0 or noise.shape[0] > 0 or rig,
            out_t.shape[0] > 0 and every == 1 and out_t.shape[0] >= n_steps + 2 and not rig)


@njit(**INLINE)
def stopped(reason, mem, stop_slot):
    """R_STOPPED if the controller set ``mem[stop_slot]`` (and nothing ended the run before)."""
    if stop_slot >= 0 and mem[stop_slot] != 0.0 and reason == R_DURATION:
        reason = R_STOPPED
    held((mem,))
    return reason


@njit(**INLINE)
def wrap_up(whole, caught, caught_at, nrec, rows, act, peaks):
    """The peaks after the last sample (read off a ``whole`` record, with its work; else, not
    caught, the peaks before the catch are all its peaks); the work read off the record, or 0."""
    peak_s, peak_u, peak_before = peaks
    if whole:
        last = caught_at[1] if caught else nrec - 1
        return record_metrics(nrec, last, rows, act, peaks, N_STATE, N_INPUT)
    if not caught:
        for j in range(N_STATE):
            peak_before[j] = peak_s[j]
    return 0.0


@njit(**FAST)
def run(plant, ctrl, rig_block, sim, outs):
    """One run: plant and controller sampled every ``dt`` with a zero-order hold.

    The controller sees the state delayed by ``delay`` samples plus ``noise[k]`` (an (n_steps + 1,
    n) array, or zero rows for none); its inputs are saturated at ``u_max`` and held over
    ``substeps`` RK4 steps. A state outside ``[lo, hi]`` (entry j) ends the run with reason
    ``why[j]``; a controller that sets ``mem[stop_slot]`` ends it with R_STOPPED (after that
    sample). Every ``record_every``-th sample goes to the record (zero rows: none). ``rc`` is the
    rig (:meth:`dipc.rig.Rig.config`; ``rc[RC_ON] == 0``: none), ``pe`` its estimator's model,
    ``unoise`` its actuators' noise ((n_steps + 1, m), or zero rows): the controller sees the
    estimate of the encoders' state, its command acts ``compute_delay`` samples later through the
    lag plus that noise, on a plant with the rig's friction; ``dist`` (zero rows: none) are
    external torques over step k after the limit and the actuators
    (:func:`dipc.loop._stages.disturb`, the rig's path). ``pushes`` (sorted by sample) kick the
    state just before that sample is measured. Returns the number of recorded rows. Metrics:
    ``peak_u``/``peak_s`` (largest |u|, |s|), ``peak_before`` (|s| up to the first entry into
    ``catch_mode``), ``final`` state, ``scal`` (SC_*; success = the run lasted and ended within
    ``tol`` of ``target``), ``cmetrics`` (the controller's slots ``cslots`` at the end);
    ``SC_WORK``: the actuators' work Σ |u_i · Δq_i| over hold intervals, q_i entry ``act[i]``.
    """
    p, s0, u_max, lo, hi, why, target, tol, angle, act = plant
    cfg, mem, mode_slot, catch_mode, stop_slot, cslots = ctrl
    noise, delay, rc, pe, unoise, pushes, dist = rig_block
    n_steps, dt, substeps, record_every = sim
    out_t, out_s, out_u, out_m, peak_u, peak_s, peak_before, final, scal, cmetrics = outs
    CTX = ctrl_prepare(cfg)  # noqa: F841 (the rendered loop unpacks it)
    rig = RIG_PATH and rc[RC_ON] > 0.0
    hist, y, u, yest, kicked, em, bufs = workspace(delay, rc, rig)
    ubuf = bufs[0]
    dyn = dynamics(p, rc, rig, dt / substeps, substeps)
    pte = param_tuple(pe) if rig else dyn[0]
    measured, whole = plan(delay, noise, rig, sim, out_t)
    # infinite bounds as the largest floats: one test per entry and sample (NaN, ±inf: false)
    blo, bhi = state_tuple(np.maximum(lo, -BIG)), state_tuple(np.minimum(hi, BIG))
    nan_u = input_tuple(np.full(N_INPUT, math.nan))
    acts = input_tuple(act)  # the actuated entries as a tuple of ints: no array in the stages
    peak_u[:] = 0.0
    peak_s[:] = 0.0
    peak_before[:] = 0.0
    s = state_tuple(s0)  # the state as a tuple of floats: registers, in the integrator too
    caught, caught_at = False, (math.nan, 0)
    work, reason, nrec, t, k, ip = 0.0, R_DURATION, 0, 0.0, 0, 0
    while True:
        t = k * dt
        s, ip = kick(k, s, pushes, ip, kicked, state_tuple)
        yt = measure(k, s, hist, y, delay, noise, rig, rc, em, pte, ubuf, yest) if measured else s
        track_peaks(whole, s, peak_s)
        store_input(u, ctrl_step(t, yt, mem, *CTX))
        mode = int(mem[mode_slot]) if mode_slot >= 0 else 0
        caught, caught_at = note_catch(whole, mode, catch_mode, caught, t, k, caught_at, peak_s,
                                       peak_before)
        if not saturate(u, u_max, N_INPUT):
            reason = R_NON_FINITE
        if RIG_PATH and rig:
            push_command(em, rc, k, input_tuple(u), N_STATE)
        nrec = record(k, t, s, input_tuple(u), mode, nrec, record_every, out_t, out_s, out_u, out_m)
        track_peaks(whole, input_tuple(u), peak_u)
        reason = stopped(reason, mem, stop_slot)
        if k >= n_steps or reason != R_DURATION:
            break
        if RIG_PATH and rig:
            s, w = rig_actuate(np.int64(k), s, dyn, acts, rc, em, bufs, unoise, u_max, dist)
            work += w
        else:
            s, work = actuate(whole, s, dyn, u, acts, work)
        k += 1
        if inside(s, blo, bhi):
            continue
        reason = left_box(s, lo, hi, why, reason)
        if reason != R_DURATION:   # the state that left the box, recorded with NaN inputs
            t = k * dt
            track_peaks(whole, s, peak_s)
            nrec = record(k, t, s, nan_u, mode, nrec, 1, out_t, out_s, out_u, out_m)
            break
    work += wrap_up(whole, caught, caught_at, nrec, (out_t, out_s, out_u, out_m), act,
                    (peak_s, peak_u, peak_before))
    finish(s, reason, (t, caught_at[0]), work, (target, tol, angle), final, scal)
    for i in range(cslots.shape[0]):
        cmetrics[i] = mem[cslots[i]]
    return nrec


@njit(**INLINE)
def draws(seed, steps, noise_std, unoise_std):
    """(measurement noise, actuators' noise) of one run of ``steps`` samples: ``std[j]`` times
    standard normals from numba's per-thread generator seeded with ``seed``, sample by sample,
    entry by entry, the measurement's first (zero rows where every σ is 0)."""
    any_noise = False
    for j in range(N_STATE):
        if noise_std[j] > 0.0:
            any_noise = True
    any_unoise = False
    for j in range(N_INPUT):
        if unoise_std[j] > 0.0:
            any_unoise = True
    if any_noise or any_unoise:
        np.random.seed(seed)  # noqa: NPY002
    noise = normals(steps + 1, noise_std, N_STATE) if any_noise else np.zeros((0, N_STATE))
    unoise = normals(steps + 1, unoise_std, N_INPUT) if any_unoise else np.zeros((0, N_INPUT))
    return noise, unoise


@njit(nogil=True, **FAST)
def run_rows(first, last, plant, ctrl, rig_block, sim, outs):
    """:func:`run` for rows ``first`` to ``last - 1`` of ``s0``; per-run rows of everything.

    Serial and without the GIL: :func:`dipc.loop.run_batch` spreads chunks of rows over Python
    threads. (numba's ``prange`` here compiled the whole loop's machine code twice more, in the
    parallel function and in its caller: 3× the cold compile of this function.)

    The blocks of :func:`run` with a row per run, except ``why``, ``target``, ``tol``,
    ``angle``, ``act`` (the plant's), the controller's ``mem_size`` (for ``mem``), slots and
    ``record_every``; the rig block is (noise σ, seeds, delay, then the arrays of a batch's
    :data:`dipc.loop.RigArrays`). Each run's noise is drawn by :func:`draws` from ``seeds[i]``
    (so a run is reproducible whatever thread runs it).
    """
    p, s0, u_max, lo, hi, why, target, tol, angle, act = plant
    cfg, mem_size, mode_slot, catch_mode, stop_slot, cslots = ctrl
    noise_std, seeds, delay, rc, pe, unoise_std, pushes, dist = rig_block
    n_steps, dt, substeps, record_every = sim
    out_t, out_s, out_u, out_m, peak_u, peak_s, peak_before, final, scal, cmetrics = outs
    for i in range(first, last):
        # private copies: slices of the shared batch arrays would share one reference count
        # across threads (an atomic counter bouncing between cores) every sample
        cf = cfg[i].copy()
        mem = np.empty(mem_size)
        ctrl_reset(mem, *ctrl_prepare(cf))
        noise, unoise = draws(seeds[i], n_steps[i], noise_std[i], unoise_std[i])
        run((p[i].copy(), s0[i], u_max[i].copy(), lo[i].copy(), hi[i].copy(), why, target, tol,
             angle, act),
            (cf, mem, mode_slot, catch_mode, stop_slot, cslots),
            (noise, delay[i], rc[i].copy(), pe[i].copy(), unoise, pushes[i].copy(),
             dist[i].copy()),
            (n_steps[i], dt[i], substeps[i], record_every),
            (out_t[i], out_s[i], out_u[i], out_m[i], peak_u[i], peak_s[i], peak_before[i],
             final[i], scal[i], cmetrics[i]))
