"""Replay a recorded run: the logged inputs played open loop into a plant from the logged state.

:func:`replay` starts the plant at the log's state at ``start`` (``--from``) and integrates each
logged interval [t_i, t_i+1] with the logged input u_i held (zero-order hold), by RK4 steps of
at most ``max_step`` (an interval is split into equal steps: a late period is integrated as
long as it was, nothing is resampled). The prediction is compared with the log at the log's
own time stamps: the error of every coordinate, and the time the angles stay within ``tol``.
:func:`prediction_horizons` does this from starts every ``every`` seconds and reports the median
time within ``tol`` (the replay target of docs/real-data.md).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._util import outdir as _outdir
from ..errors import ConfigError, field_error
from .identify import _positive
from .logs import RunLog, read_log, write_csv

#: the tolerance on every angle [rad] a prediction is "within" (docs/real-data.md)
TOL = 0.05
#: the longest RK4 step [s] of a replay (the logs' periods are 2-2.5 ms). The atan friction is
#: stiff near rest (slope cf·kf = 16 N·m·s/rad on C.1): at 1 ms RK4 drifts 2.6e-4 rad from a
#: tight DOP853 over 1.2 s, at 0.25 ms 7e-6 rad (tests/test_real_data.py)
MAX_STEP = 2.5e-4


@dataclass(frozen=True)
class Replay:
    """One replay: ``t`` the log's times from the start [s], ``logged`` and ``predicted``
    states there (plant order), ``error`` = predicted − logged, ``angles`` the indices of the
    angle entries, ``within`` the time [s] from the start the angles stayed within ``tol``
    (the whole horizon if they never left), ``tol``."""

    t: np.ndarray
    logged: np.ndarray
    predicted: np.ndarray
    error: np.ndarray
    angles: tuple
    within: float
    tol: float
    state_names: tuple

    def summary(self) -> dict:
        """The numbers of ``replay.json``."""
        worst = np.abs(self.error[:, list(self.angles)]).max(axis=1)
        return {"start": float(self.t[0]), "horizon": float(self.t[-1] - self.t[0]),
                "samples": int(len(self.t)), "tol": self.tol,
                "time_within_tol": self.within, "max_angle_error": float(worst.max()),
                "final_error": dict(zip(self.state_names, map(float, self.error[-1]), strict=True))}


def _window(log: RunLog, start: float, horizon: float | None) -> slice:
    t = log.t
    for name, v in (("from", start), ("horizon", horizon)):
        if v is not None:
            _positive(name, v, "[s]", allow_zero=True)
    if not t[0] <= start < t[-1]:
        raise field_error(ConfigError, "from", start, f"within the log's [{t[0]:g}, {t[-1]:g}) s")
    i0 = int(np.searchsorted(t, start, side="right")) - 1
    end = t[-1] if horizon is None else min(t[-1], t[i0] + horizon)
    i1 = int(np.searchsorted(t, end, side="right"))
    if i1 - i0 < 2:
        raise field_error(ConfigError, "horizon", horizon, "long enough to hold two samples")
    return slice(i0, i1)


def _integrate(plant, params, log: RunLog, sl: slice, max_step: float) -> np.ndarray:
    step = plant.k.rk4_step
    p = tuple(plant.param_array(params))
    t, u = log.t[sl], log.inputs[sl]
    out = np.empty((len(t), plant.n_state))
    s = tuple(float(v) for v in log.states[sl][0])
    out[0] = s
    for i in range(len(t) - 1):
        dt = float(t[i + 1] - t[i])
        n = max(1, math.ceil(dt / max_step - 1e-9))
        h = dt / n
        ui = tuple(float(v) for v in u[i])
        for _ in range(n):
            s = step(p, s, ui, h)
        out[i + 1] = s
    return out


def _check_every(log: RunLog, every) -> None:
    span = float(log.t[-1] - log.t[0])
    if not (isinstance(every, (int, float)) and math.isfinite(every) and 0 < every < span / 2):
        raise field_error(ConfigError, "every", every,
                          f"a number > 0 and < {span / 2:g} s (half the log's {span:g} s: at "
                          f"least one start)")


def check_request(log: RunLog, start: float | None = None, horizon: float | None = None,
                  tol: float = TOL, every: float | None = None) -> None:
    """Refuse a bad replay of ``log`` before anything is integrated: the window of
    :func:`replay` (``start`` within the log, ``horizon`` ≥ 0 holding two samples), ``tol``
    and, for :func:`prediction_horizons`, ``every``; each a one-line :class:`ConfigError`."""
    _positive("tol", tol, "[rad]")
    _window(log, float(log.t[0] if start is None else start), horizon)
    if every is not None:
        _check_every(log, every)


def replay(log: RunLog, plant, params=None, start: float | None = None,
           horizon: float | None = None, tol: float = TOL, max_step: float = MAX_STEP) -> Replay:
    """Play the log's inputs into ``plant`` (with ``params``; default its default) from the
    logged state at ``start`` (default the log's first time) for ``horizon`` seconds (default
    to the log's end); module docstring."""
    if log.states.shape[1] != plant.n_state or log.inputs.shape[1] != plant.n_input:
        raise field_error(ConfigError, "plant", plant.name, f"a plant of the log's "
                          f"{log.states.shape[1]} states and {log.inputs.shape[1]} inputs")
    _positive("tol", tol, "[rad]")
    sl = _window(log, float(log.t[0] if start is None else start), horizon)
    pred = _integrate(plant, params, log, sl, max_step)
    logged = log.states[sl]
    err = pred - logged
    angles = tuple(j for j, a in enumerate(plant.state.angles) if a)
    t = log.t[sl]
    out = np.flatnonzero(np.abs(err[:, list(angles)]).max(axis=1) > tol)
    within = float((t[out[0]] if out.size else t[-1]) - t[0])
    return Replay(t, logged, pred, err, angles, within, float(tol), tuple(plant.state.names))


def prediction_horizons(log: RunLog, plant, params=None, every: float = 0.5,
                        horizon: float = 5.0, tol: float = TOL) -> dict:
    """Replays from starts every ``every`` seconds (each up to ``horizon`` s, the log's end
    permitting): each start's time within ``tol``, and their median."""
    _check_every(log, every)
    starts = np.arange(log.t[0], log.t[-1] - 2 * every, every)
    times = [replay(log, plant, params, float(s), horizon, tol).within for s in starts]
    return {"every": float(every), "horizon": float(horizon), "tol": float(tol),
            "starts": [float(s) for s in starts], "time_within_tol": times,
            "median_time_within_tol": float(np.median(times))}


def write(rep: Replay, summary: dict, out, overwrite: bool = False) -> list:
    """``out/replay.csv`` (t, each state logged, predicted and its error), ``replay.json``
    (``summary``) and ``replay.png`` (:func:`dipc.plot.replay_figure`); the paths."""
    from ..analysis.plot import replay_figure

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    names = rep.state_names
    header = ["t"] + list(names) + [n + "_pred" for n in names] + [n + "_err" for n in names]
    write_csv(out / "replay.csv", header, np.column_stack([rep.t, rep.logged, rep.predicted,
                                                          rep.error]), overwrite)
    _outdir.write_text(out / "replay.json", json.dumps(summary, indent=2) + "\n", overwrite)
    title = (f"{Path(str(summary.get('log', ''))).name} on {summary.get('plant', '')} "
             f"({summary.get('params', '')})")
    replay_figure(rep, out / "replay.png", title, overwrite)
    return [out / "replay.csv", out / "replay.json", out / "replay.png"]


__all__ = ["Replay", "replay", "prediction_horizons", "write", "read_log", "TOL", "MAX_STEP"]
