"""The DFKI double-pendulum leaderboard's rules for the pendubot: success, criteria, score and
the robustness (v2) sweeps, on dipc's records.

The rules (dfki-ric-underactuated-lab/double_pendulum, simulation leaderboard v2, as quoted in
dipc issue 11), run by the box ``dfki`` (``src/dipc/boxes/dfki.toml``): RK4 at dt = 0.002 s with
the controller at every step (500 Hz), 10 s from hanging at rest, |τ1| ≤ 6 N·m, τ2 = 0.

* **success**: the tip height above the base, h = l1·sin θ1 + l2·sin(θ1 + θ2) (their q1 from
  hanging: the same height), exceeds 0.9·(l1 + l2) from some time to the end of the run;
  **swing-up time**: the start of that last stretch (:func:`tip_success`).
* criteria on the recorded states and applied inputs (the conventions of :mod:`dipc.criteria`,
  whose functions compute them): energy Σ|Δq1·τ1|, input cost Σ τ1²·Δt, smoothness std(Δτ1),
  velocity cost Σ (θ̇1² + θ̇2²)·Δt.
* **score** = success·(1 − (1/5)·[tanh(π·t/20) + tanh(π·E/60) + tanh(π·cost/20) +
  tanh(π·smooth/0.1) + tanh(π·vel/400)]) (:data:`NORMS`).

Robustness v2 (:func:`robustness`): from hanging, the final state within 0.35 rad (angles,
wrapped) and 1.0 rad/s (rates) of upright counts as a success; each sweep has 21 grid points,
its sub-score is the fraction of successes, the robustness score their mean. dipc's closed loop
has the parameter, velocity-noise and delay sweeps; torque noise, torque response and pushes wait
for the loop's actuator model (not run, reported as missing).
"""

from __future__ import annotations

import math

import numpy as np

from . import criteria

#: the score's normalizations (their leaderboard v2)
NORMS = {"swingup_time": 20.0, "energy": 60.0, "input_cost": 20.0, "smoothness": 0.1,
         "velocity_cost": 400.0}
#: the fraction of the full length l1 + l2 the tip must exceed
HEIGHT_FRACTION = 0.9
#: robustness: the final state's tolerances (angles [rad], rates [rad/s]) and the grid size
ROBUST_TOL = (0.35, 1.0)
GRID = 21
#: the sweeps of robustness v2, their ranges, and whether dipc's loop can run them now
SWEEPS = {"model_parameters": (0.75, 1.25), "velocity_noise": (0.0, 0.5),
          "torque_noise": (0.0, 1.1), "torque_response": (0.1, 2.0), "delay": (0.0, 0.04),
          "perturbations": (0, 50)}
RUNNABLE = ("model_parameters", "velocity_noise", "delay")


def tip_height(states, params) -> np.ndarray:
    """h = l1·sin θ1 + l2·sin(θ1 + θ2) per row of pendubot states (θ1, θ̇1, θ2, θ̇2) [m]."""
    s = np.asarray(states, dtype=float)
    return params.l1 * np.sin(s[..., 0]) + params.l2 * np.sin(s[..., 0] + s[..., 2])


def tip_success(traj, params) -> tuple[bool, float]:
    """(success, swing-up time): the tip above 0.9·(l1 + l2) from some sample to the last one
    of a run that lasted its whole duration; the time is that stretch's first sample (NaN when
    it fails)."""
    t, s, _ = criteria.finite_part(traj)
    if traj.stop_reason != "duration" or len(t) == 0:
        return False, math.nan
    above = tip_height(s, params) > HEIGHT_FRACTION * (params.l1 + params.l2)
    if not above[-1]:
        return False, math.nan
    below = np.flatnonzero(~above)
    return True, float(t[0] if below.size == 0 else t[below[-1] + 1])


def evaluate(traj, params) -> dict:
    """The leaderboard's criteria of one pendubot run, its score terms and its score."""
    ok, t_up = tip_success(traj, params)
    crit = {"success": ok, "swingup_time": t_up,
            "energy": criteria.energy(traj, "pendubot"),
            "input_cost": criteria.input_cost(traj),
            "smoothness": float(criteria.smoothness(traj)[0]),
            "velocity_cost": criteria.velocity_cost(traj),
            "max_abs_tau1": float(criteria.max_abs_u(traj)[0])}
    crit["score"] = score(crit)
    return crit


def score(crit: dict) -> float:
    """success·(1 − (1/5)·Σ tanh(π·cᵢ/nᵢ)) with :data:`NORMS` (0 for a failed run)."""
    if not crit["success"]:
        return 0.0
    return float(1.0 - sum(math.tanh(math.pi * crit[k] / n) for k, n in NORMS.items()) / len(NORMS))


def score_terms(crit: dict) -> dict:
    """tanh(π·cᵢ/nᵢ) per criterion: what each costs the score (×1/5)."""
    return {k: math.tanh(math.pi * crit[k] / n) for k, n in NORMS.items()}


def run(controller: str = "impulse", params=None, duration: float = 10.0, **settings):
    """One run under the rules (500 Hz, one RK4 step per sample, |τ1| ≤ 6 N·m, from hanging)."""
    from .core.registry import plant as registered_plant
    from .runs import RunSettings, simulate_plant

    pl = registered_plant("pendubot")
    params = pl.preset("dfki_c1") if params is None else params
    rs = RunSettings(control_rate=500.0, substeps=1, u_max=(6.0,))
    return simulate_plant(pl, controller, pl.start, duration, params=params, settings=rs,
                          controller_settings_=settings or None)


def _final_ok(final) -> np.ndarray:
    f = np.atleast_2d(np.asarray(final, dtype=float))
    e1 = (f[:, 0] - 0.5 * math.pi + math.pi) % (2 * math.pi) - math.pi
    e2 = (f[:, 2] + math.pi) % (2 * math.pi) - math.pi
    a, r = ROBUST_TOL
    return (np.abs(e1) <= a) & (np.abs(e2) <= a) & (np.abs(f[:, 1]) <= r) & (np.abs(f[:, 3]) <= r)


def robustness(controller: str = "impulse", params=None, duration: float = 10.0, seed: int = 0,
               **settings) -> dict:
    """The runnable sweeps of robustness v2 (:data:`RUNNABLE`): ``{sweep: fraction}``, plus
    ``score`` (the mean over the runnable sweeps) and ``missing`` (the sweeps dipc's loop cannot
    run yet). Model parameters: each of the plant's parameters scaled by 21 factors in
    [0.75, 1.25], the controller keeping dfki_c1 (the fraction over all of them); velocity noise:
    σ on θ̇1 and θ̇2; delay: 0 … 40 ms in whole samples (2 ms)."""
    from .core.registry import plant as registered_plant
    from .runs import simulate_many_plant

    pl = registered_plant("pendubot")
    params = pl.preset("dfki_c1") if params is None else params
    common = dict(plant="pendubot", controller=controller, params=params, control_rate=500.0,
                  substeps=1, u_max=[6.0], **settings)
    out = {}
    factors = np.linspace(*SWEEPS["model_parameters"], GRID)
    fields = [f for f in pl.param_fields if f not in ("g", "l2")]
    runs = {f"plant_{f}": [] for f in pl.param_fields}
    skipped = 0
    for f in fields:
        for c in factors:
            row = {g: getattr(params, g) for g in pl.param_fields}
            if f.startswith("I"):   # dfki's inertias are about the joints
                m, d = row["m" + f[1:]], row["d" + f[1:]]
                row[f] = c * (row[f] + m * d * d) - m * d * d
                if row[f] < 0:      # below m·d²: no rigid link has it (our I is about the COM)
                    skipped += 1
                    continue
            else:
                row[f] *= c
            for g in pl.param_fields:
                runs[f"plant_{g}"].append(row[g])
    n = len(runs["plant_g"])
    r = simulate_many_plant(np.tile(pl.start, (n, 1)), duration, **common, **runs)
    out["model_parameters"] = float(np.mean(_final_ok(r["final_state"])))
    out["model_parameters_skipped"] = skipped
    sig = np.linspace(*SWEEPS["velocity_noise"], GRID)
    noise = np.zeros((GRID, 4))
    noise[:, 1] = noise[:, 3] = sig
    r = simulate_many_plant(np.tile(pl.start, (GRID, 1)), duration, **common, noise_std=noise,
                            seed=seed)
    out["velocity_noise"] = float(np.mean(_final_ok(r["final_state"])))
    delays = np.rint(np.linspace(*SWEEPS["delay"], GRID) * 500.0).astype(int)
    r = simulate_many_plant(np.tile(pl.start, (GRID, 1)), duration, **common, delay=delays.tolist())
    out["delay"] = float(np.mean(_final_ok(r["final_state"])))
    out["score"] = float(np.mean([out[k] for k in RUNNABLE]))
    out["missing"] = [k for k in SWEEPS if k not in RUNNABLE]
    return out
