"""The Python engine: a controller with no compiled form (a Python callable
``controller(t, measured) -> inputs``), on any plant, in a Python loop over samples.

Each sample goes through the stages of the compiled loop (:mod:`dipc.loop`) in the same order
and with the same kernels where there is one: pushes (:func:`dipc.loop._stages.kick`'s rule),
measure (the delay ring and the noise of ``sense``), the controller, saturate, record, then the
plant's own RK4 step over the hold (:func:`dipc.loop._stages.hold` with the plant's
``rk4_step``) and the box check; so a controller run here and its compiled form run there give
the same trajectory to rounding. No rig (its estimator and actuators are compiled stages).
"""

from __future__ import annotations

import math

import numpy as np

from .._util.scalar import wrap_angle
from ..errors import SimulationError, field_error
from ..loop._stages import R_DURATION, R_NON_FINITE, hold


class _Record:
    """The recorded rows and the metrics every run reports, sample by sample."""

    def __init__(self, n: int, m: int):
        self.rows: list = []
        self.peak_s, self.peak_u, self.peak_before = np.zeros(n), np.zeros(m), np.zeros(n)
        self.caught_at, self.work = (math.nan, 0), 0.0

    def add(self, k, t, s, u, mode, every=1):
        if every == 1 or k % every == 0:
            self.rows.append((t, s, u, mode))

    def peaks(self, s, u=None):
        np.maximum(self.peak_s, np.abs(s), out=self.peak_s)
        if u is not None:
            np.maximum(self.peak_u, np.abs(u), out=self.peak_u)

    def note_catch(self, mode, catch_mode, t, k):
        caught = not math.isnan(self.caught_at[0])
        if mode == catch_mode and not caught:
            self.peak_before[:] = self.peak_s
            self.caught_at = (t, k)
        elif mode != catch_mode and caught:
            self.caught_at = (math.nan, 0)


def _inputs(controller, t, y, m):
    try:
        u = np.array(controller(t, y), dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise field_error(SimulationError, "controller", type(controller).__name__,
                          f"callable as controller(t, measured) -> {m} numbers ({exc})") from None
    if u.shape != (m,):
        raise field_error(SimulationError, "controller", f"{u.size} inputs", f"{m}, one per input")
    return u


def _box_reason(s, lo, hi, why) -> int:
    """The compiled loop's box check: not finite, else the first entry beyond its bound."""
    if not np.all(np.isfinite(s)):
        return R_NON_FINITE
    out = np.flatnonzero((s > hi) | (s < lo))
    return int(why[out[0]]) if out.size else R_DURATION


def _settled(plant, s) -> bool:
    st = plant.state
    e = [wrap_angle(v - g) if a else v - g for v, g, a in zip(s, st.target, st.angles, strict=True)]
    return all(abs(v) <= tol for v, tol in zip(e, st.tol, strict=True))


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
    hist, rec = np.empty((delay + 1, n)), _Record(n, m)
    s, reason, k, ip, t, mode = np.array(s0, dtype=float), R_DURATION, 0, 0, 0.0, 0
    while True:
        t = k * dt
        while ip < kicks.shape[0] and kicks[ip, 0] <= k:
            s = s + kicks[ip, 1:] if kicks[ip, 0] == k else s
            ip += 1
        hist[k % (delay + 1)] = s
        y = hist[(k - delay) % (delay + 1) if k >= delay else 0].copy()
        y += noise[k] if noise.shape[0] else 0.0
        u = np.clip(_inputs(controller, t, y, m), -u_max, u_max)
        mode = int(getattr(controller, "mode_code", 0))
        rec.peaks(s, u)
        rec.note_catch(mode, catch_mode, t, k)
        reason = R_DURATION if np.all(np.isfinite(u)) else R_NON_FINITE
        rec.add(k, t, s, u, mode, rs.record_every)
        if k >= n_steps or reason != R_DURATION:
            break
        after = np.array(hold(pt, tuple(s), tuple(u), dt / sub, sub, kern.rk4_step))
        rec.work += float(np.sum(np.abs(u * (after[act] - s[act]))))
        s, k = after, k + 1
        reason = _box_reason(s, lo, hi, why)
        if reason != R_DURATION:   # the state that left the box, recorded with NaN inputs
            t = k * dt
            rec.peaks(s)
            rec.add(k, t, s, np.full(m, math.nan), mode)
            break
    if math.isnan(rec.caught_at[0]):
        rec.peak_before[:] = rec.peak_s
    ts, ss, us, ms = zip(*rec.rows, strict=True)
    return {"t": np.array(ts), "states": np.array(ss), "inputs": np.array(us),
            "modes": np.array(ms, dtype=np.int64), "peak_u": rec.peak_u, "peak_s": rec.peak_s,
            "peak_before": rec.peak_before, "final": s.copy(),
            "success": reason == R_DURATION and _settled(plant, s), "reason": reason,
            "t_end": float(t), "t_catch": float(rec.caught_at[0]), "work": rec.work,
            "controller": {}}
