"""Numbers read off a trajectory (pure functions; nothing here simulates).

The keys of :func:`summary` are the stable ones of ``metrics.json`` (DESIGN.md). The compiled
batch path computes the same quantities inside its loop; a test holds the two to each other.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _sim_core as sc
from .._util.scalar import wrap_angle
from ..errors import ConfigError, field_error
from ..model import STATE_NAMES
from ..params import Params
from ..trajectory import Trajectory, mode_label


def peak_abs(traj: Trajectory, column: str, t_from: float = -math.inf, t_to: float = math.inf) -> float:
    """max |·| of a state or input column (``x``, ``u1``, …) over samples with t_from ≤ t ≤ t_to."""
    sel = (traj.t >= t_from) & (traj.t <= t_to)
    if column in ("u1", "u2"):
        v = traj.inputs[sel, ("u1", "u2").index(column)]
    else:
        v = traj.states[sel, STATE_NAMES.index(column)]
    v = v[np.isfinite(v)]
    return float(np.max(np.abs(v))) if v.size else 0.0


def mode_segments(traj: Trajectory) -> list[tuple[str, int, int]]:
    """The runs of one mode: (mode name, first sample, one past the last sample), in order."""
    modes = np.asarray(traj.modes)
    if not modes.size:
        return []
    cuts = np.concatenate([[0], np.flatnonzero(modes[1:] != modes[:-1]) + 1, [modes.size]])
    return [(mode_label(traj.mode_names, modes[a]), int(a), int(b))
            for a, b in zip(cuts[:-1], cuts[1:], strict=True)]


def mode_entries(traj: Trajectory, mode: str) -> np.ndarray:
    """Times at which the run entered ``mode``."""
    return np.array([e.time for e in traj.mode_switches() if e.data.get("mode") == mode])


def t_balance(traj: Trajectory) -> float:
    """Time the LQR took over for good: the last entry into ``balance`` if the run ends there."""
    if not len(traj) or traj.mode_at(-1) != "balance":
        return math.nan
    ent = mode_entries(traj, "balance")
    return float(ent[-1]) if ent.size else math.nan


def t_pump_end(traj: Trajectory) -> float:
    """Time pumping last stopped with E2 − (predicted stopping loss) ≈ E2T (entry into coast)."""
    ent = mode_entries(traj, "coast")
    return float(ent[-1]) if ent.size else math.nan


def maneuvers(traj: Trajectory) -> int:
    """Number of energy-pumping rest-to-rest maneuvers (entries into drive_ccw or drive_cw)."""
    return int(mode_entries(traj, "drive_ccw").size + mode_entries(traj, "drive_cw").size)


def drains(traj: Trajectory) -> int:
    """Number of energy-removing maneuvers (entries into drain_ccw or drain_cw)."""
    return int(mode_entries(traj, "drain_ccw").size + mode_entries(traj, "drain_cw").size)


def success(traj: Trajectory) -> bool:
    """Balanced at the end: ran its full duration and ends within 0.01 rad and 0.01 m of the
    upright with every rate below 0.05 per second."""
    return bool(traj.stop_reason == "duration" and len(traj)
                and sc.is_balanced(*[float(v) for v in traj.states[-1]]))


def final_error(traj: Trajectory) -> np.ndarray:
    """Final state minus the upright, angles wrapped to (−π, π]."""
    e = np.array(traj.states[-1], dtype=float)
    e[2], e[4] = wrap_angle(e[2] - math.pi / 2), wrap_angle(e[4])
    return e


def settling_time(traj: Trajectory) -> float:
    """First time after which the run stays balanced (tolerances of :func:`success`) to the end."""
    states = np.ascontiguousarray(traj.states, dtype=np.float64)
    i = int(sc.settled_from(states))
    return math.nan if i >= len(traj.t) else float(traj.t[i])


def _record_every(traj: Trajectory) -> int:
    sim = (traj.scenario or {}).get("sim") or {}
    return int(sim.get("record_every", 1))


def energy_spent(traj: Trajectory) -> float:
    """Energy the actuators spend [J]: Σ over hold intervals of |u1·Δx| + |u2·Δθ1|.

    Over one hold interval the inputs are constant, so u1·Δx + u2·Δθ1 is their exact work (the
    work–energy balance of eq. (11) per sample; ``tests/test_energy.py``); the absolute value
    counts braking as spent, not recovered (no regeneration). It is exact while ẋ and θ̇1 keep
    their sign within each interval and a lower bound otherwise. Needs every sample recorded
    (``SimConfig.record_every = 1``); ``simulate_many`` accumulates the same sum in its loop.
    """
    every = _record_every(traj)
    if every != 1:
        raise ConfigError(f"record_every = {every}: energy_spent needs every sample recorded "
                          "(record_every = 1)")
    if len(traj) < 2:
        return 0.0
    s, u = traj.states, traj.inputs
    w = np.abs(u[:-1, 0] * np.diff(s[:, 0])) + np.abs(u[:-1, 1] * np.diff(s[:, 2]))
    return float(np.sum(w))


def summary(traj: Trajectory, params: Params | None = None) -> dict:
    """The stable metrics of ``metrics.json``; a time that never came is NaN (``null`` in JSON)."""
    if traj.scenario.get("plant", "dipc") != "dipc":
        raise field_error(ConfigError, "trajectory", f"a run of the {traj.scenario['plant']}",
                          "a run of the DIPC (another plant's metrics are in "
                          "traj.scenario['metrics'], written by dipc.simulate_plant)")
    tb = t_balance(traj)
    e2t = params.E2T if params is not None else traj.scenario.get("E2T", math.nan)
    before = peak_abs(traj, "x", t_to=tb if math.isfinite(tb) else math.inf)
    return {"success": success(traj), "t_pump_end": t_pump_end(traj), "t_balance": tb,
            "maneuvers": maneuvers(traj), "drains": drains(traj),
            **{f"max_abs_{c}": peak_abs(traj, c) for c in ("u1", "u2", "x")},
            "max_abs_x_before_balance": before,
            "final_state": [float(v) for v in traj.states[-1]], "E2T": float(e2t),
            "stop_reason": traj.stop_reason, "settling_time": settling_time(traj),
            "energy_spent": energy_spent(traj) if _record_every(traj) == 1 else math.nan,
            "duration": float(traj.t[-1]) if len(traj) else 0.0}


def to_jsonable(value):
    """Metrics as plain JSON values: NaN and ±inf become ``None`` (``null``), arrays lists."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    return value


def write_json(metrics: dict, path, overwrite: bool = False):
    """Write ``metrics`` as ``metrics.json`` (NaN → null); refuses to overwrite unless
    ``overwrite=True``. The file appears only when complete."""
    import json

    from .._util.outdir import as_path, write_text

    path = as_path(path, "path")
    text = json.dumps(to_jsonable(metrics), indent=2, allow_nan=False) + "\n"
    return write_text(path, text, overwrite)
