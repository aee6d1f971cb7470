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
wrapped) and 1.0 rad/s (rates) of upright counts as a success; each sweep has 21 grid points
(the perturbations: 50 seeded profiles), its sub-score is the fraction of successes, the
robustness score the mean of the six. The actuator's sweeps run on the loop's rig
(:class:`dipc.rig.Rig`: ``input_noise_std``, ``actuator_response``); dfki's perturbations
(Gaussian torque pulses on both joints, :func:`perturbation_draw`) become per-sample kicks of the
rates on the loop's pushes (:func:`perturbation_pushes`).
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
#: the rotor and joint-friction fields, zero in dfki_c1: not swept (the rigid body's are)
_DRIVE_FIELDS = ("Ir1", "Ir2", "gr1", "gr2", "b1", "b2", "cf1", "cf2", "kf")
#: the sweeps of robustness v2 and their ranges (the perturbations: how many seeded profiles)
SWEEPS = {"model_parameters": (0.75, 1.25), "velocity_noise": (0.0, 0.5),
          "torque_noise": (0.0, 1.1), "torque_response": (0.1, 2.0), "delay": (0.0, 0.04),
          "perturbations": (0, 50)}
RUNNABLE = tuple(SWEEPS)
#: dfki's perturbation profiles (their robustness v2 benchmark script): per profile, 3 Gaussian
#: torque pulses per joint at centres at least 1 s apart, widths σ in [0.05, 0.1] s, amplitudes
#: ±[0.5, 5] N·m, added to both joints' torques (joint 2's too, which has no motor)
PERTURBATION = {"per_joint": 3, "min_t_dist": 1.0, "sigma": (0.05, 0.1), "amplitude": (0.5, 5.0)}
#: a pulse is kicked in from −CUT·σ to +CUT·σ about its centre (beyond: below 4e-6 of its peak)
CUT = 5.0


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


def perturbation_draw(rng: np.random.Generator, tmax: float = 10.0, per_joint: int | None = None,
                      min_t_dist: float | None = None, sigma=None, amplitude=None):
    """One of dfki's random perturbation profiles: (centres, widths, amplitudes), each (2,
    per_joint) [s, s, N·m], row j the pulses of joint j. As dfki draws them: 2·per_joint centres,
    the first min_t_dist + U·w after 0 and each next min_t_dist + U·w after the one before
    (w = (tmax − (2·per_joint + 1)·min_t_dist)/(2·per_joint)), shuffled among the joints; widths
    uniform in ``sigma``; amplitudes of random sign, |A| uniform in ``amplitude``
    (:data:`PERTURBATION` by default)."""
    per = PERTURBATION["per_joint"] if per_joint is None else int(per_joint)
    gap = PERTURBATION["min_t_dist"] if min_t_dist is None else float(min_t_dist)
    s_lo, s_hi = PERTURBATION["sigma"] if sigma is None else sigma
    a_lo, a_hi = PERTURBATION["amplitude"] if amplitude is None else amplitude
    n = 2 * per
    room = (tmax - (n + 1) * gap) / n
    if per < 1 or room < 0:
        raise ValueError(f"per_joint = {per}: {n} pulses at least {gap:g} s apart do not fit in "
                         f"{tmax:g} s (at most {int((tmax / gap - 1) // 2)} per joint)")
    mu = np.cumsum(gap + rng.random(n) * room)
    rng.shuffle(mu)
    mu = mu.reshape(2, per)
    sig = s_lo + rng.random((2, per)) * (s_hi - s_lo)
    amp = rng.uniform(-(a_hi - a_lo), a_hi - a_lo, size=(2, per))
    amp += a_lo * np.sign(amp)
    return mu, sig, amp


def perturbation_torque(t, mu, sig, amp) -> np.ndarray:
    """(len(t), 2) the profile's torques on joints 1 and 2 at times ``t``: Σ A·exp(−(t − μ)²/2σ²)."""
    t = np.asarray(t, dtype=float)[:, None]
    out = np.zeros((t.shape[0], 2))
    for j in range(2):
        out[:, j] = np.sum(amp[j] * np.exp(-((t - mu[j]) ** 2) / (2.0 * sig[j] ** 2)), axis=1)
    return out


def perturbation_pushes(params, mu, sig, amp, duration: float = 10.0, dt: float = 0.002) -> list:
    """The profile as pushes of the compiled loop (a list of (time [s], 4 state increments)):
    dfki adds the pulse torque τ(t_k) to both joints over step k (held, as the controller's
    torque); here step k's pulse becomes a kick Δq̇ = M⁻¹·τ(t_k)·dt of the rates at t_{k+1}, with
    M the pendubot's mass matrix at θ2 = 0 (the chain straight, where the runs balance), every
    sample within ±:data:`CUT`·σ of a centre."""
    from .plants.generated import pendubot as kern

    p = tuple(float(v) for v in params.as_array())
    (up, _h) = kern.mass_bias(p, (0.5 * math.pi, 0.0, 0.0, 0.0))
    minv = np.linalg.inv(np.array([[up[0], up[1]], [up[1], up[2]]]))
    n = int(round(duration / dt))
    k = np.arange(n)
    near = np.zeros(n, dtype=bool)
    for m, s in zip(np.ravel(mu), np.ravel(sig), strict=True):
        near |= np.abs(k * dt - m) <= CUT * s
    k = k[near]
    dq = perturbation_torque(k * dt, mu, sig, amp) @ minv.T * dt
    return [(float((kk + 1) * dt), (0.0, float(a), 0.0, float(b)))
            for kk, (a, b) in zip(k, dq, strict=True)]


def sweep_runs(sweep: str, params, seed: int = 0, duration: float = 10.0, dt: float = 0.002):
    """(grid values, per-run settings of :func:`dipc.runs.simulate_many_plant`) of one sweep of
    robustness v2, from hanging (see :func:`robustness`)."""
    from .core.registry import plant as registered_plant
    from .rig import Rig

    pl = registered_plant("pendubot")
    if sweep not in SWEEPS:
        raise ValueError(f"sweep = {sweep!r}: one of " + ", ".join(SWEEPS))
    if sweep == "model_parameters":
        factors = np.linspace(*SWEEPS[sweep], GRID)
        fields = [f for f in pl.param_fields if f not in ("g", "l2") + _DRIVE_FIELDS]
        runs = {f"plant_{f}": [] for f in pl.param_fields}
        values = []
        for f in fields:
            for c in factors:
                row = {g: getattr(params, g) for g in pl.param_fields}
                if f.startswith("I"):   # dfki's inertias are about the joints
                    m, d = row["m" + f[1:]], row["d" + f[1:]]
                    row[f] = c * (row[f] + m * d * d) - m * d * d
                    if row[f] < 0:      # below m·d²: no rigid link has it (our I is about the COM)
                        continue
                else:
                    row[f] *= c
                values.append((f, float(c)))
                for g in pl.param_fields:
                    runs[f"plant_{g}"].append(row[g])
        return values, runs
    if sweep == "perturbations":
        rng = np.random.default_rng([seed, 11])
        draws = [perturbation_draw(rng, duration) for _ in range(SWEEPS[sweep][1])]
        return draws, {"pushes": [perturbation_pushes(params, *d, duration, dt) for d in draws]}
    v = np.linspace(*SWEEPS[sweep], GRID)
    if sweep == "velocity_noise":
        noise = np.zeros((GRID, 4))
        noise[:, 1] = noise[:, 3] = v
        return v, {"noise_std": noise, "seed": seed}
    if sweep == "torque_noise":   # dfki: on the joints with a torque limit, joint 1 here
        return v, {"rig": [Rig(input_noise_std=(float(a),)) for a in v], "seed": seed}
    if sweep == "torque_response":
        return v, {"rig": [Rig(actuator_response=(float(a),)) for a in v]}
    return v, {"delay": np.rint(v / dt).astype(int).tolist()}


def robustness(controller: str = "impulse", params=None, duration: float = 10.0, seed: int = 0,
               sweeps=None, **settings) -> dict:
    """The six sweeps of robustness v2 (:data:`SWEEPS`, or those named in ``sweeps``):
    ``{sweep: fraction}``, plus ``score`` (their mean), ``missing`` (the sweeps of v2 not
    run) and ``successes`` ({sweep: each run's verdict, in the order of :func:`sweep_runs`}). Model parameters: each of the plant's parameters scaled by 21 factors in
    [0.75, 1.25], the controller keeping dfki_c1 (the fraction over all of them); velocity noise:
    σ on θ̇1 and θ̇2; torque noise: σ on τ1 (``Rig.input_noise_std``); torque response: k of
    τ ← τ + k·(τ_des − τ) per step (``Rig.actuator_response``); delay: 0 … 40 ms in whole
    samples (2 ms); perturbations: 50 seeded profiles of dfki's torque pulses
    (:func:`perturbation_draw`, :func:`perturbation_pushes`)."""
    from .core.registry import plant as registered_plant
    from .runs import simulate_many_plant

    pl = registered_plant("pendubot")
    params = pl.preset("dfki_c1") if params is None else params
    names = tuple(SWEEPS) if sweeps is None else tuple(sweeps)
    for s in names:
        if s not in SWEEPS:
            raise ValueError(f"sweeps: {s!r} is not a sweep of robustness v2 (" + ", ".join(SWEEPS) + ")")
    common = dict(plant="pendubot", controller=controller, params=params, control_rate=500.0,
                  substeps=1, u_max=[6.0], **settings)
    out = {}
    for s in names:
        values, extra = sweep_runs(s, params, seed, duration)
        n = len(values)
        r = simulate_many_plant(np.tile(pl.start, (n, 1)), duration, **common, **extra)
        ok = _final_ok(r["final_state"])
        out[s] = float(np.mean(ok))
        out.setdefault("successes", {})[s] = [bool(v) for v in ok]
        if s == "model_parameters":
            out["model_parameters_skipped"] = (len(pl.param_fields) - 2 - len(_DRIVE_FIELDS)) * GRID - n
    out["score"] = float(np.mean([out[k] for k in names]))
    out["missing"] = [k for k in SWEEPS if k not in names]
    return out
