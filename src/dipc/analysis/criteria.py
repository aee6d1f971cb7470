"""Criteria of one run, read off its record, for any plant; the benchmark's score.

Every function takes a :class:`~dipc.Trajectory` of any registered plant (its columns named by
``traj.state_names`` / ``traj.input_names``, its plant by ``traj.plant``) and reads the plant's
declarations: the target state and tolerances of its state :class:`~dipc.core.spaces.Space`
(the success region), which entries are angles, which coordinate each input drives
(``plant.actuated``) and which entries the rail and joint-1 limits bound (``plant.limits``).

Sampling conventions (one rule for all): row ``i`` of ``inputs`` is held over
``[t[i], t[i+1])`` (a zero-order hold), so the *applied* inputs are rows ``0 … n−2``; a sum
``Σ f·Δt`` is ``Σ_{i=0}^{n−2} f_i·(t[i+1] − t[i])`` (the left rectangle rule: exact for the held
inputs, first order in Δt for a state). A run that stopped early (a limit, a non-finite state)
is read up to its last finite sample.

=========================  ==================================================================
``success``                the plant's test: the run lasted its duration and its final state
                           lies in the success region (what the closed loop reports)
``swingup_time``           the first sample time from which the state never leaves the success
                           region (NaN when the run fails)
``energy``                 Σ_i Σ_k |u_k[i]·(q_k[i+1] − q_k[i])| over the actuated coordinates
                           q_k (the actuators' work per hold interval, braking counted as spent)
``max_abs_u``              max |u_k| per input over the applied inputs
``integrated_abs_u``       Σ |u_k|·Δt per input
``input_cost``             Σ uᵀu·Δt (all inputs; N² and (N·m)² add up on the DIPC)
``smoothness``             std(Δu_k) per input (Δ between consecutive applied inputs)
``velocity_cost``          Σ q̇ᵀq̇·Δt over every velocity of the state (m/s and rad/s)
``max_cart_travel``        max |x| of the rail coordinate (NaN: no cart)
``max_th1_dev``            max |θ1 − θ1*| of the joint-1 coordinate, unwrapped
``step_time``              the controller's compute time per control step (:func:`step_time`)
=========================  ==================================================================

The score (:func:`score`) is the DFKI double-pendulum leaderboard v2's form,
success·(1 − (1/5)·Σ tanh(π·cᵢ/nᵢ)) over the swing-up time, energy, input cost, smoothness and
velocity cost, with the DIPC's normalizations :func:`normalizations` (their derivation is in its
docstring and in docs/comparison.md).
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..core.registry import plant as registered_plant

#: the criteria of :func:`evaluate` that are one number per run
SCALARS = ("success", "swingup_time", "energy", "input_cost", "velocity_cost", "max_cart_travel",
           "max_th1_dev")
#: the criteria of :func:`evaluate` that are one number per input
PER_INPUT = ("max_abs_u", "integrated_abs_u", "smoothness")
#: the five criteria of the score, in its order
SCORED = ("swingup_time", "energy", "input_cost", "smoothness", "velocity_cost")


def _plant(traj, plant=None):
    plant = traj.plant if plant is None else plant
    return registered_plant(plant) if isinstance(plant, str) else plant


def finite_part(traj):
    """(t, states, inputs) up to the last sample whose time and state are finite."""
    t = np.asarray(traj.t, dtype=float)
    s = np.asarray(traj.states, dtype=float)
    ok = np.isfinite(t) & np.all(np.isfinite(s), axis=1)
    n = len(t) if ok.all() else int(np.argmin(ok))
    return t[:n], s[:n], np.asarray(traj.inputs, dtype=float)[:n]


def _applied(traj):
    """The applied inputs (rows 0…n−2 of the finite part), their hold intervals Δt and the
    number of inputs."""
    t, _, u = finite_part(traj)
    return u[:-1], np.diff(t), u.shape[1]


def wrapped_error(states, space) -> np.ndarray:
    """states − target, the angle entries wrapped to [−π, π)."""
    e = np.asarray(states, dtype=float) - np.asarray(space.target, dtype=float)
    ang = np.asarray(space.angles, dtype=bool)
    e[..., ang] = (e[..., ang] + math.pi) % (2 * math.pi) - math.pi
    return e


def in_region(states, space) -> np.ndarray:
    """Per row: within the success tolerances of the target (angles wrapped)."""
    return np.all(np.abs(wrapped_error(states, space)) <= np.asarray(space.tol, dtype=float), axis=-1)


def success(traj, plant=None) -> bool:
    """The plant's success test: the run lasted its whole duration (``stop_reason`` is
    ``duration``) and its final state lies in the success region."""
    pl = _plant(traj, plant)
    t, s, _ = finite_part(traj)
    return bool(traj.stop_reason == "duration" and len(t) and in_region(s[-1], pl.state))


def swingup_time(traj, plant=None) -> float:
    """The time after which the state never leaves the success region: the first sample time
    from which every later sample is in it. NaN when the run fails (:func:`success`)."""
    pl = _plant(traj, plant)
    if not success(traj, pl):
        return math.nan
    t, s, _ = finite_part(traj)
    out = np.flatnonzero(~in_region(s, pl.state))
    return float(t[0] if out.size == 0 else t[out[-1] + 1])


#: the mode a catch controller holds the links in (every shipped swing-up's catch)
CATCH_MODE = "balance"


def held(traj) -> bool:
    """The run lasted its whole duration and ended in its catch controller's mode
    (:data:`CATCH_MODE`): the studies' outcomes "success" and "caught, not settled" together.
    A box whose plant cannot settle into the success region (friction at a passive joint turns
    the balance into a limit cycle) scores this instead (``[benchmark] success = "held"``)."""
    names = tuple(getattr(traj, "mode_names", ()) or ())
    if traj.stop_reason != "duration" or not len(traj.modes) or CATCH_MODE not in names:
        return False
    return int(traj.modes[-1]) == names.index(CATCH_MODE)


def held_time(traj) -> float:
    """The start of the last uninterrupted stretch in the catch mode, NaN unless :func:`held`."""
    if not held(traj):
        return math.nan
    code = tuple(traj.mode_names).index(CATCH_MODE)
    out = np.flatnonzero(np.asarray(traj.modes) != code)
    return float(traj.t[0] if out.size == 0 else traj.t[out[-1] + 1])


def energy(traj, plant=None) -> float:
    """Σ_i Σ_k |u_k[i]·Δq_k[i]| over the actuated coordinates q_k = ``plant.actuated[k]`` [J]:
    the work of each held input over its interval, counted positive whatever its sign."""
    pl = _plant(traj, plant)
    _, s, _ = finite_part(traj)
    if len(s) < 2:
        return 0.0
    ua = _applied(traj)[0]
    dq = np.diff(s[:, list(pl.actuated)], axis=0)
    return float(np.sum(np.abs(ua * dq)))


def max_abs_u(traj) -> np.ndarray:
    """max |u_k| per input over the applied inputs."""
    ua, _, m = _applied(traj)
    return np.max(np.abs(ua), axis=0) if len(ua) else np.zeros(m)


def integrated_abs_u(traj) -> np.ndarray:
    """Σ |u_k|·Δt per input [N·s, N·m·s]."""
    ua, dt, _ = _applied(traj)
    return np.sum(np.abs(ua) * dt[:, None], axis=0)


def input_cost(traj) -> float:
    """Σ uᵀu·Δt over the applied inputs."""
    ua, dt, _ = _applied(traj)
    return float(np.sum(np.sum(ua * ua, axis=1) * dt))


def smoothness(traj) -> np.ndarray:
    """std(Δu_k) per input: the standard deviation of the change between consecutive applied
    inputs (0 for an input that changes by the same step every sample)."""
    ua, _, m = _applied(traj)
    if len(ua) < 2:
        return np.zeros(m)
    return np.std(np.diff(ua, axis=0), axis=0)


def velocity_cost(traj) -> float:
    """Σ q̇ᵀq̇·Δt over every velocity of the state (the odd entries: each coordinate is followed
    by its rate), left rectangle rule."""
    t, s, _ = finite_part(traj)
    if len(t) < 2:
        return 0.0
    v = s[:-1, 1::2]
    return float(np.sum(np.sum(v * v, axis=1) * np.diff(t)))


def max_cart_travel(traj, plant=None) -> float:
    """max |x| of the coordinate the rail bounds (NaN for a plant without a cart)."""
    pl = _plant(traj, plant)
    if "rail" not in pl.limits:
        return math.nan
    _, s, _ = finite_part(traj)
    return float(np.max(np.abs(s[:, pl.limits["rail"]])))


def max_th1_dev(traj, plant=None) -> float:
    """max |θ1 − θ1*| of the coordinate the joint-1 limits bound, against its target, unwrapped
    (a full turn of link 1 counts as one); NaN for a plant without joint-1 limits."""
    pl = _plant(traj, plant)
    if "joint1" not in pl.limits:
        return math.nan
    j = pl.limits["joint1"]
    _, s, _ = finite_part(traj)
    return float(np.max(np.abs(s[:, j] - pl.state.target[j])))


def evaluate(traj, plant=None, success_test: str = "settled") -> dict:
    """Every criterion of one run but the compute time: the SCALARS as floats, the PER_INPUT
    ones as ``{name}_{input}`` (e.g. ``max_abs_u_u1``). ``success_test``: ``"settled"`` (the
    plant's success region, :func:`success`) or ``"held"`` (:func:`held`; the swing-up time is
    then :func:`held_time`)."""
    pl = _plant(traj, plant)
    if success_test == "held":
        ok, t_up = held(traj), held_time(traj)
    else:
        ok, t_up = success(traj, pl), swingup_time(traj, pl)
    out = {"success": float(ok), "swingup_time": t_up,
           "energy": energy(traj, pl), "input_cost": input_cost(traj),
           "velocity_cost": velocity_cost(traj), "max_cart_travel": max_cart_travel(traj, pl),
           "max_th1_dev": max_th1_dev(traj, pl)}
    for name, f in (("max_abs_u", max_abs_u), ("integrated_abs_u", integrated_abs_u),
                    ("smoothness", smoothness)):
        for inp, v in zip(pl.inputs.names, f(traj), strict=True):
            out[f"{name}_{inp}"] = float(v)
    return out


# --------------------------------------------------------------------------- the score

def normalizations(params=None) -> dict:
    """The normalizations nᵢ of the score for the DIPC, from its parameters (default: the
    paper's). Each is the value of its criterion that the score penalises almost fully
    (tanh(π) = 0.996), chosen from the physics of the task, not from any method's runs:

    * ``swingup_time``: 10 s, the benchmark's run length: a swing-up that takes the whole run
      is worth nothing on time;
    * ``energy``: 10·ΔV, ΔV = 2·g·(m1·d1 + m2·(l1 + d2)) the potential energy from both links
      hanging to upright (the least any swing-up from hanging must spend): spending ten times
      the minimum is fully penalised;
    * ``input_cost``: (F² + τ²)·10 s, F = (m0 + m1 + m2)·g (the force that accelerates the whole
      system at 1 g) and τ = g·(m1·d1 + m2·(l1 + d2)) (the torque that holds both links
      horizontal): both held for the whole run;
    * ``smoothness``: 0.1·√(F² + τ²): inputs that jump by a tenth of those scales every sample
      (at the benchmark's 1 kHz) — the norm of std(Δu) over the inputs is compared;
    * ``velocity_cost``: ω2²·10 s, ω2 = √(4·m2·g·d2 / (I2 + m2·d2²)) the rate link 2 needs at
      the bottom of its swing to reach upright (on a fixed link 1): a swing-up moves that fast
      for about a second (tanh(π/10) = 0.30); moving so for the whole run is fully penalised.
    """
    from ..params import PAPER

    p = PAPER if params is None else params
    n_t = 10.0
    tau = p.g * (p.m1 * p.d1 + p.m2 * (p.l1 + p.d2))
    force = (p.m0 + p.m1 + p.m2) * p.g
    return {"swingup_time": n_t, "energy": 10.0 * 2.0 * tau,
            "input_cost": (force ** 2 + tau ** 2) * n_t,
            "smoothness": 0.1 * math.sqrt(force ** 2 + tau ** 2),
            "velocity_cost": 4.0 * p.m2 * p.g * p.d2 / (p.I2 + p.m2 * p.d2 ** 2) * n_t}


def score_terms(crit: dict, inputs, norms: dict) -> dict:
    """cᵢ of the score from :func:`evaluate`'s output: the smoothness is the norm of the
    per-input std(Δu) (as Σ uᵀu is the norm of the inputs)."""
    smooth = math.sqrt(sum(crit[f"smoothness_{u}"] ** 2 for u in inputs))
    c = {k: smooth if k == "smoothness" else crit[k] for k in SCORED}
    return {k: c[k] for k in norms}


def score(crit: dict, inputs=("u1", "u2"), norms: dict | None = None) -> float:
    """success·(1 − (1/5)·Σ tanh(π·cᵢ/nᵢ)) over :data:`SCORED` (0 for a failed run)."""
    norms = normalizations() if norms is None else norms
    if not crit["success"]:
        return 0.0
    c = score_terms(crit, inputs, norms)
    return float(1.0 - sum(math.tanh(math.pi * c[k] / norms[k]) for k in SCORED) / len(SCORED))


# --------------------------------------------------------------------------- compute time

def step_time(controller, traj, plant=None, repeat: int = 3) -> dict:
    """The controller's compute time per control step [s], measured by replaying the run's
    recorded states through :class:`dipc.realtime.Realtime` (the compiled step the closed loop
    calls, one Python call per sample, as a hardware loop calls it).

    ``gross``: the mean time of one call (the controller's step and the wrapper's call);
    ``overhead``: the same replay through the registry's ``constant`` controller (a step that
    computes nothing: what the call itself costs); ``net`` = gross − overhead, the step's own
    cost (it can be ≈ 0 for a cheap step, within the timer's noise). The best of ``repeat``
    replays each, alternating, on a freshly reset controller. The replayed measurement is the
    recorded state: the very inputs of a noise- and delay-free run.
    """
    from ..core.registry import controller as make
    from ..realtime import Realtime

    pl = _plant(traj, plant)
    t, s, _ = finite_part(traj)
    meas = np.ascontiguousarray(s)
    times = [float(v) for v in t]
    rt = Realtime(controller, pl)
    base = Realtime(make("constant", pl), pl)

    def replay(r) -> float:
        r.reset()
        step = r._rt_step   # the kernel Realtime.step_at calls after its argument checks
        ws = r._ws
        t0 = time.perf_counter()
        for i in range(len(times)):
            step(ws, times[i], meas[i])
        return (time.perf_counter() - t0) / max(1, len(times))

    replay(rt), replay(base)   # compile / load both kernels first
    gross, over = math.inf, math.inf
    for _ in range(max(1, repeat)):
        gross = min(gross, replay(rt))
        over = min(over, replay(base))
    return {"gross": gross, "overhead": over, "net": max(0.0, gross - over)}


__all__ = ["evaluate", "success", "swingup_time", "energy", "max_abs_u", "integrated_abs_u",
           "input_cost", "smoothness", "velocity_cost", "max_cart_travel", "max_th1_dev",
           "in_region", "wrapped_error", "finite_part", "normalizations", "score",
           "score_terms", "step_time", "SCALARS", "PER_INPUT", "SCORED"]
