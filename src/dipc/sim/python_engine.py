"""The Python engine: a controller with no compiled form (a Python callable
``controller(t, measured) -> inputs``), on any plant, in a Python loop over samples.

Each sample goes through the stages of the compiled loop (:mod:`dipc.loop`) in the same order
and with the same kernels where there is one: pushes (:func:`dipc.loop._stages.kick`'s rule),
measure (the delay ring and the noise of ``sense``), the controller, saturate, record, then the
plant's own RK4 step over the hold (the rule of :func:`dipc.loop._stages.hold`, the plant's
``rk4_step`` called from Python) and the box check; so a controller run here and its compiled
form run there give the same trajectory to rounding. No rig (its estimator and actuators are
compiled stages), so no external torques either (the loop's ``disturb``, a stage of the rig's
path).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import SimulationError, field_error
from ..loop._stages import R_DURATION, R_NON_FINITE, settled


def _inputs(controller, t, y, m):
    try:
        u = np.array(controller(t, y), dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise field_error(SimulationError, "controller", type(controller).__name__,
                          f"callable as controller(t, measured) -> {m} numbers ({exc})") from None
    if u.shape != (m,):
        raise field_error(SimulationError, "controller", f"{u.size} inputs", f"{m}, one per input")
    return u


def _hold(rk4_step, pt, s, u, h: float, substeps: int) -> tuple:
    """The loop's hold (:func:`dipc.loop._stages.hold`: ``substeps`` calls of the plant's
    compiled ``rk4_step``, the same kernel, so the same numbers), looped here in Python: that
    compiled stage takes ``rk4_step`` as an argument, which numba cannot cache when it is called
    from Python (it compiled again in every process and wrote a new cache file each time)."""
    s, ut = tuple(s), tuple(u)
    for _ in range(substeps):
        s = rk4_step(pt, s, ut, h)
    return s


def _box_reason(s, lo, hi, why) -> int:
    """The compiled loop's box check: not finite, else the first entry beyond its bound."""
    if not np.all(np.isfinite(s)):
        return R_NON_FINITE
    out = np.flatnonzero((s > hi) | (s < lo))
    return int(why[out[0]]) if out.size else R_DURATION


def run(plant, params_array, controller, s0, n_steps: int, rs, noise, pushes=None,
        catch_mode=None) -> dict:
    """One run of ``controller`` (called from Python every sample) on ``plant``: the
    arguments and the returned dict of :func:`dipc.loop.run` (``rs`` a checked
    :class:`~dipc.sim.runs.RunSettings` for the rates, limits, delay and recording; no
    controller metrics). ``catch_mode``: the mode whose first sample is the catch (None:
    none)."""
    kern, n, m = plant.k, plant.n_state, plant.n_input
    pt, dt, sub, delay = kern.param_tuple(np.asarray(params_array, dtype=float)), rs.dt, rs.substeps, rs.delay
    u_max, (lo, hi, why), act = rs.u_max_array(plant), rs.box(plant), list(plant.actuated)
    kicks = np.zeros((0, n + 1)) if pushes is None else np.asarray(pushes, dtype=float)
    hist, rows, peak_s, peak_u = np.empty((delay + 1, n)), [], np.zeros(n), np.zeros(m)
    s, k, ip, work, caught, peak_before = np.array(s0, dtype=float), 0, 0, 0.0, (math.nan, 0), None
    while True:
        t = k * dt
        while ip < kicks.shape[0] and kicks[ip, 0] <= k:
            s = s + kicks[ip, 1:] if kicks[ip, 0] == k else s
            ip += 1
        hist[k % (delay + 1)] = s
        y = hist[(k - delay) % (delay + 1) if k >= delay else 0] + (noise[k] if noise.shape[0] else 0.0)
        u = np.clip(_inputs(controller, t, y, m), -u_max, u_max)
        mode = int(getattr(controller, "mode_code", 0))
        peak_s, peak_u = np.maximum(peak_s, np.abs(s)), np.maximum(peak_u, np.abs(u))
        if (mode == catch_mode) != (not math.isnan(caught[0])):   # entered or left the mode
            caught, peak_before = ((t, k), peak_s.copy()) if mode == catch_mode else ((math.nan, 0), None)
        reason = R_DURATION if np.all(np.isfinite(u)) else R_NON_FINITE
        if k % rs.record_every == 0:
            rows.append((t, s, u, mode))
        if k >= n_steps or reason != R_DURATION:
            break
        after = np.array(_hold(kern.rk4_step, pt, s, u, dt / sub, sub))
        work += float(np.sum(np.abs(u * (after[act] - s[act]))))
        s, k = after, k + 1
        reason = _box_reason(s, lo, hi, why)
        if reason != R_DURATION:   # the state that left the box, recorded with NaN inputs
            t, peak_s = k * dt, np.maximum(peak_s, np.abs(s))
            rows.append((t, s, np.full(m, math.nan), mode))
            break
    ts, ss, us, ms = zip(*rows, strict=True)
    st = plant.state   # the compiled loop's rule, run as Python
    ok = getattr(settled, "py_func", settled)(s, st.target, st.tol, st.angles)  # numba or not
    return {"t": np.array(ts), "states": np.array(ss), "inputs": np.array(us),
            "modes": np.array(ms, dtype=np.int64), "peak_u": peak_u, "peak_s": peak_s,
            "peak_before": peak_s if peak_before is None else peak_before, "final": s.copy(),
            "success": reason == R_DURATION and ok, "reason": reason,
            "t_end": float(t), "t_catch": float(caught[0]), "work": work, "controller": {}}
