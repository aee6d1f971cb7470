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

Robustness v2 (:func:`robustness`): six sweeps as dfki's own harness runs them (their
``leaderboard/pendubot/robustness_v2/benchmark_controller.py`` and the ``benchmarker`` of
``src/python/double_pendulum/analysis/benchmark.py`` it calls; :data:`SWEEPS`,
:data:`MODEL_GRID`): from hanging, a run succeeds when its final state is within (strictly) 0.35
rad (angles, wrapped) and 1.0 rad/s (rates) of upright; a sub-score is the share of grid values
that pass (the noise sweeps: a value passes when more than half of its 10 runs do; the
perturbations: the share of the 50 profiles that pass), the robustness score the mean of the six
(their ``benchmark_scores.get_scores`` and ``create_leaderboard.py``). The actuator's sweeps run
on the loop's rig (:class:`dipc.rig.Rig`: ``input_noise_std``, ``actuator_response``); dfki's
perturbations (Gaussian torque pulses drawn for both joints, :func:`perturbation_draw`) are the
loop's external torques (``disturbance``, :func:`perturbation_disturbance`), added after the
torque limit and through the plant's actuation, so that, as on their pendubot, only joint 1's
act. Not run while the plant lacks them: the model sweep's motor
inertia, damping and Coulomb friction (:func:`model_missing`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..analysis import criteria
from ..core.registry import plant as registered_plant
from ..errors import ParameterError
from ..sim.rig import Rig
from ..sim.runs import RunSettings, simulate_many_plant, simulate_plant

#: the score's normalizations (their leaderboard v2)
NORMS = {"swingup_time": 20.0, "energy": 60.0, "input_cost": 20.0, "smoothness": 0.1,
         "velocity_cost": 400.0}
#: the fraction of the full length l1 + l2 the tip must exceed
HEIGHT_FRACTION = 0.9
#: robustness: the final state's tolerances (angles [rad], rates [rad/s]; a success is strictly
#: inside, their ``benchmarker.check_goal_success`` with ``check_only_final_state``) and the
#: number of values of every grid (their ``N_var``)
ROBUST_TOL = (0.35, 1.0)
GRID = 21
#: the pendubot's parameters the rules run (dfki's design C.1, model parameters 1.0)
PRESET = "dfki_c1"


class Sweep(NamedTuple):
    """One sweep of robustness v2 as dfki's harness runs it: ``grid`` the (low, high) of its
    :data:`GRID` evenly spaced values (None: the model sweep's are :data:`MODEL_GRID`, the
    perturbations' are random profiles), ``runs`` per value (the perturbations: profiles, one run
    each), ``majority``: a value passes when more than half of its runs do (else every run
    counts alone)."""
    grid: tuple | None
    runs: int = 1
    majority: bool = False


#: the sweeps of robustness v2 (their ``benchmark_controller``: the grids; ``benchmarker.benchmark``'s
#: ``repetitions=10``, which the script leaves at its default, for both noise sweeps;
#: ``benchmark_scores``: the majority of a noise value's runs); velocity noise on q̇1, q̇2
#: (``meas_noise_mode = "vel"``), torque noise on the joints with a torque limit (joint 1), delay
#: [s] on positions and rates (``delay_mode = "posvel"``), perturbations: 50 profiles
SWEEPS = {"model_parameters": Sweep(None),
          "velocity_noise": Sweep((0.0, 0.5), runs=10, majority=True),
          "torque_noise": Sweep((0.0, 1.1), runs=10, majority=True),
          "torque_response": Sweep((0.1, 2.0)),
          "delay": Sweep((0.0, 0.04)),
          "perturbations": Sweep(None, runs=50)}
RUNNABLE = tuple(SWEEPS)
#: the model sweep in dfki's parameters (their ``mpar_vars``, in order; the plant changes, the
#: controller keeps the nominal model): ("rel", lo, hi): the nominal value × GRID factors in
#: [lo, hi] (their ``get_par_list``); ("abs", lo, hi): GRID values in [lo, hi]. Ir the motor
#: inertia [kg·m²] (with their plant's default gear ratio 6), m1r1 and m2r2 the products m·r
#: [kg·m] (r changes, m and the inertia about the joint do not), I1 and I2 the inertias about the
#: joints [kg·m²], m2 [kg] (r2 and I2 about the joint kept), b1, b2 the damping [N·m·s] and cf1, cf2
#: the Coulomb friction [N·m] of their b·q̇ + cf·atan(100·q̇), both negative too; their nominal
#: plant (``sim_parameters.py``) has Ir = b = cf = 0, as dipc's
MODEL_GRID = {"Ir": ("abs", 0.0, 1e-4), "m1r1": ("rel", 0.75, 1.25), "I1": ("rel", 0.75, 1.25),
              "b1": ("abs", -0.1, 0.1), "cf1": ("abs", -0.2, 0.2), "m2r2": ("rel", 0.75, 1.25),
              "m2": ("rel", 0.75, 1.25), "I2": ("rel", 0.75, 1.25), "b2": ("abs", -0.1, 0.1),
              "cf2": ("abs", -0.2, 0.2)}
#: the fields of dipc's pendubot each of them needs: Ir is their one motor inertia on both rotors
#: (Ir1 = Ir2) at their plant's default gear ratio (GEAR_RATIO: their benchmarker does not pass
#: one), the Coulomb friction cf·atan(kf·q̇) at their kf = FRICTION_K. A parameter whose fields the
#: plant lacks is listed by :func:`model_missing` and not run (today: the motor inertia, the
#: damping and the Coulomb friction; the plant's rotor and friction fields will make them run)
MODEL_FIELDS = {"Ir": ("Ir1", "Ir2", "gr1", "gr2"), "m1r1": ("d1", "I1"), "I1": ("I1",),
                "b1": ("b1",), "cf1": ("cf1", "kf"), "m2r2": ("d2", "I2"), "m2": ("m2", "I2"),
                "I2": ("I2",), "b2": ("b2",), "cf2": ("cf2", "kf")}
GEAR_RATIO, FRICTION_K = 6.0, 100.0
#: dfki's perturbation profiles (their robustness v2 script): per profile, 3 Gaussian torque
#: pulses per joint at centres at least 1 s apart, widths σ in [0.05, 0.1] s, amplitudes
#: ±[0.5, 5] N·m, added to both joints' torques after the torque limit; their plant's torque map
#: B = diag(1, 0) (``DoublePendulumPlant``: torque limit 0 on joint 2) multiplies joint 2's by 0,
#: as the loop's ``disturbance`` does on a passive joint (``applied``: how the runs take them, part
#: of a benchmark cell's key, so cells measured with the earlier kicks of the rates are run again)
PERTURBATION = {"per_joint": 3, "min_t_dist": 1.0, "sigma": (0.05, 0.1), "amplitude": (0.5, 5.0),
                "applied": "torque after the limit"}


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
    return float(1.0 - sum(score_terms(crit).values()) / len(NORMS)) if crit["success"] else 0.0


def score_terms(crit: dict) -> dict:
    """tanh(π·cᵢ/nᵢ) per criterion: what each costs the score (×1/5)."""
    return {k: math.tanh(math.pi * crit[k] / n) for k, n in NORMS.items()}


def run(controller: str = "impulse", params=None, duration: float = 10.0, **settings):
    """One run under the rules (500 Hz, one RK4 step per sample, |τ1| ≤ 6 N·m, from hanging)."""
    pl = registered_plant("pendubot")
    params = pl.preset(PRESET) if params is None else params
    rs = RunSettings(control_rate=500.0, substeps=1, u_max=(6.0,))
    return simulate_plant(pl, controller, pl.start, duration, params=params, settings=rs,
                          controller_settings_=settings or None)


def _final_ok(final) -> np.ndarray:
    e = criteria.wrapped_error(np.atleast_2d(final), registered_plant("pendubot").state)
    a, r = ROBUST_TOL
    return np.all(np.abs(e) < (a, r, a, r), axis=-1)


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
    t = np.asarray(t, dtype=float)[:, None, None]
    return np.sum(amp * np.exp(-((t - mu) ** 2) / (2.0 * sig ** 2)), axis=2)


def perturbation_disturbance(mu, sig, amp, duration: float = 10.0, dt: float = 0.002):
    """The profile as the loop's external torques (``disturbance`` of
    :func:`dipc.runs.simulate_many_plant`), one row per step, as dfki's simulator applies it:
    their array is the pulses' torques on joints 1 and 2 at j·dt (``arange(0, tmax, dt)``,
    their ``get_gaussian_perturbation_array``), and step k adds its entry int(t/dt) after the
    torque limit, t their clock summed step by step (from 2 s on mostly k − 1: the sum falls
    short of k·dt). The loop's actuation drops joint 2's torque (the pendubot's passive joint),
    as their B = diag(1, 0) does."""
    n = int(round(duration / dt))
    table = perturbation_torque(np.arange(n) * dt, mu, sig, amp)
    clock = np.concatenate([[0.0], np.cumsum(np.full(n - 1, dt))])   # their t += dt
    return table[(clock / dt).astype(np.int64)]


def _joint_model(params) -> dict:
    """dfki's names of the nominal pendubot's model (their inertias about the joints)."""
    return {"m1r1": params.m1 * params.d1, "I1": params.I1 + params.m1 * params.d1 ** 2,
            "m2r2": params.m2 * params.d2, "m2": params.m2,
            "I2": params.I2 + params.m2 * params.d2 ** 2}


def model_values(name: str, params) -> np.ndarray:
    """The :data:`GRID` values of one :data:`MODEL_GRID` parameter about the nominal ``params``
    (dfki's units: m·r [kg·m], inertias about the joints [kg·m²])."""
    kind, lo, hi = MODEL_GRID[name]
    v = np.linspace(lo, hi, GRID)
    return v if kind == "abs" else v * _joint_model(params)[name]


def model_missing(params) -> list:
    """The :data:`MODEL_GRID` parameters the plant of ``params`` has no fields for
    (:data:`MODEL_FIELDS`): not run."""
    have = set(params.as_dict())
    return [n for n, f in MODEL_FIELDS.items() if not set(f) <= have]


def model_plant(params, name: str, value: float):
    """The pendubot's parameters with dfki's parameter ``name`` set to ``value`` (m·r: r
    changes, m and the inertia about the joint do not; m2: r2 and I2 about the joint kept), or
    None where dipc's parameters refuse them (e.g. an inertia about the centre of mass,
    I_joint − m·r², below what the plant allows; dfki runs those)."""
    if name not in MODEL_GRID or name in model_missing(params):
        raise ValueError(f"model parameter {name!r}: dipc's pendubot has no such parameter "
                         "(not yet: " + ", ".join(model_missing(params)) + ")")
    j, v = _joint_model(params), float(value)
    m1, m2 = params.m1, v if name == "m2" else params.m2
    r1 = v / m1 if name == "m1r1" else params.d1
    r2 = v / m2 if name == "m2r2" else params.d2
    j1, j2 = (v if name == k else j[k] for k in ("I1", "I2"))
    extra = ({"Ir1": v, "Ir2": v, "gr1": GEAR_RATIO, "gr2": GEAR_RATIO} if name == "Ir"
             else {name: v, "kf": FRICTION_K} if name.startswith("cf")
             else {name: v} if name in ("b1", "b2") else {})
    try:
        return params.replace(m2=m2, d1=r1, d2=r2, I1=j1 - m1 * r1 ** 2, I2=j2 - m2 * r2 ** 2,
                              **extra)
    except ParameterError:
        return None


def model_sweep(params) -> tuple[list, dict, list]:
    """(the runs' (name, value), their ``plant_<field>`` settings, the (name, value) pairs
    dipc's parameters refuse) of the model sweep over :data:`MODEL_GRID` less
    :func:`model_missing`."""
    values, skipped = [], []
    runs = {f"plant_{f}": [] for f in params.as_dict()}
    missing = model_missing(params)
    for name in MODEL_GRID:
        for v in model_values(name, params) if name not in missing else ():
            row = model_plant(params, name, v)
            if row is None:
                skipped.append((name, float(v)))
                continue
            values.append((name, float(v)))
            for f, x in row.as_dict().items():
                runs[f"plant_{f}"].append(x)
    return values, runs, skipped


def sweep_runs(sweep: str, params, seed: int = 0, duration: float = 10.0, dt: float = 0.002):
    """(values, per-run settings of :func:`dipc.runs.simulate_many_plant`) of one sweep of
    robustness v2, from hanging (see :func:`robustness`): a value's ``runs`` (:data:`SWEEPS`)
    are adjacent; the model sweep's values are (dfki's name, value), the perturbations' the
    profiles."""
    if sweep not in SWEEPS:
        raise ValueError(f"sweep = {sweep!r}: one of " + ", ".join(SWEEPS))
    if sweep == "model_parameters":   # (values, runs; not the refused pairs)
        return model_sweep(params)[:2]
    if sweep == "perturbations":
        rng = np.random.default_rng([seed, 11])
        draws = [perturbation_draw(rng, duration) for _ in range(SWEEPS[sweep].runs)]
        return draws, {"disturbance": np.stack([perturbation_disturbance(*d, duration, dt)
                                                for d in draws])}
    v = np.linspace(*SWEEPS[sweep].grid, GRID)
    each = np.repeat(v, SWEEPS[sweep].runs)
    if sweep == "velocity_noise":
        return v, {"noise_std": np.outer(each, (0.0, 1.0, 0.0, 1.0)), "seed": seed}
    if sweep == "torque_noise":   # dfki: on the joints with a torque limit, joint 1 here
        return v, {"rig": [Rig(input_noise_std=(float(a),)) for a in each], "seed": seed}
    if sweep == "torque_response":
        return v, {"rig": [Rig(actuator_response=(float(a),)) for a in each]}
    # their measurement: the state int(delay/dt) steps back (Simulator.get_measurement)
    return v, {"delay": [int(a / dt) for a in each]}


def sub_score(sweep: str, ok) -> tuple[np.ndarray, float]:
    """(each value's verdict, the sub-score) of one sweep from its runs' successes ``ok`` (in the
    order of :func:`sweep_runs`): with ``majority`` a value passes when more than half of its
    runs do; the sub-score is the share of values that pass (the perturbations: of profiles)."""
    ok = np.asarray(ok, dtype=bool)
    sw = SWEEPS[sweep]
    passed = ok.reshape(-1, sw.runs).mean(axis=1) > 0.5 if sw.majority else ok
    return passed, float(np.mean(passed))


def robustness(controller: str = "impulse", params=None, duration: float = 10.0, seed: int = 0,
               sweeps=None, **settings) -> dict:
    """The six sweeps of robustness v2 (:data:`SWEEPS`, or those named in ``sweeps``; their runs
    :func:`sweep_runs`) as dfki's harness runs them: ``{sweep: sub-score}`` (:func:`sub_score`),
    plus ``score`` (their mean), ``missing`` (the sweeps not run), ``successes`` ({sweep: each
    value's verdict}), ``runs`` ({sweep: each run's}) and, with the model sweep,
    ``model_parameters_missing`` (:func:`model_missing`: not run, so that sub-score is over the
    rest) and ``model_parameters_skipped`` (the pairs dipc's parameters refuse,
    :func:`model_plant`). Torque response: k of τ ← τ + k·(τ_des − τ) per step; delay in whole
    samples (2 ms). Noise and profiles draw from ``seed`` (dfki's from numpy's unseeded global
    generator)."""
    pl = registered_plant("pendubot")
    params = pl.preset(PRESET) if params is None else params
    names = tuple(SWEEPS) if sweeps is None else tuple(sweeps)
    for s in names:
        if s not in SWEEPS:
            raise ValueError(f"sweeps: {s!r} is not a sweep of robustness v2 (" + ", ".join(SWEEPS) + ")")
    common = dict(plant="pendubot", controller=controller, params=params, control_rate=500.0,
                  substeps=1, u_max=[6.0], **settings)
    out = {"successes": {}, "runs": {}}
    for s in names:
        values, extra = sweep_runs(s, params, seed, duration)
        n = len(values) * (SWEEPS[s].runs if SWEEPS[s].majority else 1)
        r = simulate_many_plant(np.tile(pl.start, (n, 1)), duration, **common, **extra)
        ok = _final_ok(r["final_state"])
        passed, out[s] = sub_score(s, ok)
        out["successes"][s], out["runs"][s] = passed.tolist(), ok.tolist()
        if s == "model_parameters":
            out["model_parameters_missing"] = model_missing(params)
            out["model_parameters_skipped"] = model_sweep(params)[2]
    out["score"] = float(np.mean([out[k] for k in names]))
    out["missing"] = [k for k in SWEEPS if k not in names]
    return out
