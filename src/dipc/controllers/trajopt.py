"""``trajopt``: a swing-up trajectory of a chain (the DIPC, the pendubot) by direct
collocation, tracked by a time-varying LQR and handed to the generic LQR at its end.

The modern form of the method of J. Rubi, A. Rubio and A. Avello, "Swing-Up Control Problem for
a Self-Erecting Double Inverted Pendulum", *IEE Proc. – Control Theory Appl.* 149(2), March
2002, pp. 169–175 (the paper's reference [3]): an optimized trajectory tracked by a
gain-scheduled LQR. Here the trajectory is the solution of a nonlinear program (CasADi, IPOPT)
and the schedule a TVLQR along it.

The plan (:func:`plan`). Hermite–Simpson collocation in its separated form over ``knots``
equal intervals of length h = T/knots: states X and inputs U at the knots and at the interval
midpoints (2·knots + 1 points), with, on each interval [k, k+1] and midpoint m,

    x_{k+1} − x_k − h/6·(f_k + 4·f_m + f_{k+1}) = 0,     x_m − (x_k + x_{k+1})/2 − h/8·(f_k − f_{k+1}) = 0,

f = ẋ(x, u) of the plant (any chain of :mod:`dipc.plants.chain` with one or two inputs; the
state's sizes, its angles, its rail and joint-1 entries and its actuated coordinates are the
plant's). The dynamics are the project's one description of the plant, the
SymPy chain of :mod:`dipc.plants.chain` (M(q)·q̈ + h(q, q̇) = B·u), converted expression by
expression to CasADi (:func:`casadi_dynamics`; tests/test_trajopt.py checks it against the
plant's numba ``deriv``). Start x_0 = the run's start (``plan_start``; by default the plant's start:
the DIPC's is the paper's (34), the pendubot's hanging); end x_P = upright at rest (the angles at
the multiple of 2π nearest the start) with u_P = 0; the box's limits as bounds: |u1| ≤ u1_max,
|u2| ≤ u2_max (the inputs the plant has), |x| ≤ rail_max, th1_min ≤ θ1 ≤ th1_max at every point, each tightened by
``limit_margin`` (0.9: the tracker's feedback needs room — a minimum-time plan on the limits
themselves leaves it none, and from both the paper's start and hanging its run left the ±0.3 m
rail within 0.6 s; :func:`plan_limits`). Objective ``effort``:
minimum ∫ uᵀRu dt (Simpson's rule, R the LQR's input weight) over the fixed ``horizon``;
``time``: minimum T + effort_weight·∫ uᵀRu dt with T free in (0, ``horizon``] (it needs finite
input limits: without them a swing-up has no minimum time). ``dfki`` (a plant of one input:
the pendubot under the dfki rules, :mod:`dipc.dfki`): T free as for ``time`` and the objective
the dfki score's own cost, Σ tanh(π·cᵢ/nᵢ) over its five criteria (:data:`dipc.dfki.NORMS`),
each cᵢ estimated from the plan as the run that follows it and then rests upright for the
rest of ``run_duration`` would measure it (:func:`plan_criteria`); solved first with each
tanh at its slope at 0 (π·cᵢ/nᵢ, a sum of the five criteria, convex in none of them but without
the tanh's flat tails), then from that plan.

The tracker (:func:`tvlqr`). Along the plan, A(t), B(t) from the plant's linearization
(:meth:`dipc.core.plant.Plant.linearize`) at each point, linear in t between points; the
Riccati equation −Ṗ = AᵀP + PA − PBR⁻¹BᵀP + Q integrated backwards from P(T) = the continuous
LQR's P at upright; K(t) = R⁻¹BᵀP(t). Q and R (settings ``q``, ``r``) are by default the
DIPC's Bryson weights (the paper's supervisor's, docs/decisions.md) and for the pendubot
:data:`TRACKER_WEIGHTS` (Bryson's on the angles, ten times on the rates, R = 10: chosen by
dfki's robustness v2). The compiled step (:mod:`dipc.controllers._trajopt_kernels`) interpolates
x_ref, u_ref and K linearly between points and applies u_ref + K·(x_ref − y) (angle errors
wrapped) in mode ``track`` while t < T, then the generic LQR (discrete at the control rate, the
same Q and R) in mode ``balance``. If the solver finds no plan, the LQR runs from the start
(mode ``balance`` throughout) and the run's metric ``plan_found`` is 0. The metric
``plan_start_error`` is the largest entry of |x_ref − y| at the first sample: a run started
elsewhere than ``plan_start`` shows there.

The disk cache (:func:`cache_dir`): one JSON file per plan under a key (SHA-256) of the plant's
name and parameters, the start, the limits, the settings, the weights, the control rate and
:data:`FORMAT`; a second call with the same key loads it and does not solve. The solve time the
benchmark reports is the one measured when the plan was solved (kept in the file).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import operator
import os
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np

from ..core.settings import per_input, per_state, setting, values_of
from ..errors import ConfigError, DipcWarning, field_error
from . import _trajopt_kernels as kern
from ._pump import KernelFace
from ._swing_base import _integer, check_positive, need
from .impulse import catch_weights, unset_weights

#: the version of the plan files (part of the cache key: a change of the method bumps it)
FORMAT = 3
#: what a plan file says it is
KIND = "dipc trajopt plan"
OBJECTIVES = ("auto", "effort", "time", "dfki")
#: objective ``dfki``: the smoothing of |q̇·u| in the energy criterion, √((q̇·u)² + ε²) [W],
#: and the width [m] of the step ½(1 + tanh((h* − h)/w)) that counts the time the tip spends
#: below the rules' height h* (the swing-up time's estimate)
ENERGY_EPS, TIP_WIDTH = 1e-2, 1e-2
EXTRA = "pip install 'dipc[trajopt]'"
MODE_NAMES = ("track", "balance")


def _require():
    """(casadi, sympy), or one line naming the extra that installs them."""
    try:
        import casadi
        import sympy
    except ImportError as exc:
        raise ConfigError(f"controller 'trajopt' needs casadi and sympy ({exc.name} is missing): "
                          f"{EXTRA}") from None
    return casadi, sympy


# --------------------------------------------------------------------------- the dynamics

def _to_casadi(expr, env: dict, ca):
    """A SymPy expression of Add, Mul, Pow, sin, cos, symbols and numbers as a CasADi SX."""
    import sympy as sp

    if expr.is_Symbol:
        return env[expr]
    if expr.is_Number:
        return float(expr)
    args = [_to_casadi(a, env, ca) for a in expr.args]
    if expr.is_Add or expr.is_Mul:   # left to right, as SymPy lists the terms
        return functools.reduce(operator.add if expr.is_Add else operator.mul, args)
    if expr.is_Pow:
        return args[0] ** args[1]
    for fn in ("sin", "cos", "atan"):
        if isinstance(expr, getattr(sp, fn)):
            return getattr(ca, fn)(args[0])
    raise NotImplementedError(f"no CasADi form for {type(expr).__name__} in {expr}")


def _symbols(chain_name: str):
    """(casadi, the chain's derivation, CasADi symbols of its state, inputs and parameters, the
    map from SymPy's symbols to them)."""
    ca, _ = _require()
    from ..plants.chain import derive, shipped

    d = derive(shipped(chain_name))
    xs = ca.SX.sym("x", len(d.state))
    us = ca.SX.sym("u", len(d.u))
    ps = ca.SX.sym("p", len(d.params))
    env = {sym: v[i] for syms, v in ((d.state, xs), (d.u, us), (d.params, ps))
           for i, sym in enumerate(syms)}
    return ca, d, xs, us, ps, env


@functools.cache
def casadi_tip_height(chain_name: str = "pendubot"):
    """``y(x, p)``: the height of the chain's tip (the last link's end) above its base, from
    the chain's points (:func:`dipc.plants.chain.derive`)."""
    ca, d, xs, _, ps, env = _symbols(chain_name)
    return ca.Function("tip", [xs, ps], [_to_casadi(d.points[-1][1], env, ca)], ["x", "p"], ["y"])


@functools.cache
def casadi_dynamics(chain_name: str = "dipc"):
    """``f(x, u, p) -> ẋ`` as a CasADi Function, from the SymPy chain of
    :mod:`dipc.plants.chain` (M·q̈ + h = B·u solved for q̈): the state and the parameters in
    the chain's order (for the DIPC: the plant's)."""
    ca, d, xs, us, ps, env = _symbols(chain_name)
    nq = len(d.q)
    m = ca.SX(nq, nq)
    rhs = ca.SX(nq, 1)
    for i in range(nq):
        for j in range(nq):
            m[i, j] = _to_casadi(d.M[i, j], env, ca)
        rhs[i] = functools.reduce(operator.add, [float(d.B[i, j]) * us[j] for j in range(len(d.u))
                                                 if d.B[i, j] != 0], -_to_casadi(d.h[i], env, ca))
    qdd = ca.solve(m, rhs)
    xdot = ca.vertcat(*[e for i in range(nq) for e in (xs[2 * i + 1], qdd[i])])
    return ca.Function("f", [xs, us, ps], [xdot], ["x", "u", "p"], ["xdot"])


# --------------------------------------------------------------------------- settings

@dataclass(frozen=True)
class TrajoptSettings:
    """The settings of the registry's ``trajopt`` (module docstring). The limits are the box's:
    the benchmark gives them (``u1_max``, ``u2_max``, ``rail_max``, ``th1_min``, ``th1_max``) and
    the start of each run (``plan_start``). ``requires``: the extra's packages (the benchmark's
    default list leaves the controller out where they are missing)."""

    requires: ClassVar[tuple] = ("casadi", "sympy")

    objective: str = setting("auto", "", "'effort' (min ∫uᵀRu dt, fixed duration), 'time' "
                             "(min T, needs finite u1_max and u2_max), 'dfki' (the dfki "
                             "score's cost terms of the plan's criteria, T free; one input) or "
                             "'auto' ('dfki' on a plant of one input, else 'effort')")
    horizon: float = setting(2.5, "s", "the plan's length (effort) or its upper bound (time)")
    knots: int = setting(60, "", "Hermite–Simpson intervals (2·knots + 1 points)")
    effort_weight: float = setting(0.01, "1/(N²·s)", "weight of ∫uᵀRu dt beside T (objective 'time')")
    u1_max: float = setting(math.inf, "N", "limit on |u1| in the plan (inf: none)")
    u2_max: float = setting(math.inf, "N·m", "limit on |u2| in the plan (inf: none)")
    rail_max: float = setting(math.inf, "m", "limit on |x| in the plan (inf: none)")
    th1_min: float = setting(-math.inf, "rad", "lower limit on θ1 in the plan")
    th1_max: float = setting(math.inf, "rad", "upper limit on θ1 in the plan")
    limit_margin: float = setting(0.9, "", "the plan keeps within this share of the input limits, "
                                  "the rail and the θ1 range (room for the tracker's feedback)")
    plan_start: tuple | None = per_state(math.nan, doc="the state the plan starts from (the "
                                         "run's start; NaN, the default: the plant's start, the "
                                         "DIPC's the paper's (34), the pendubot's hanging)")
    run_duration: float = setting(10.0, "s", "objective 'dfki': the run whose criteria the "
                                  "plan's estimate (the smoothness's std counts its every sample)")
    q: tuple | None = per_state(-1.0, doc="diagonal of the tracker's and the catch's Q (−1: the "
                                "plant's, TRACKER_WEIGHTS or Bryson's)")
    r: tuple | None = per_input(-1.0, doc="diagonal of the tracker's and the catch's R (−1: the "
                                "plant's, TRACKER_WEIGHTS or Bryson's; also the effort objective's)")
    catch_r: tuple | None = per_input(-1.0, doc="diagonal of the catch's R (−1: the tracker's r)")
    max_iter: int = setting(1000, "", "IPOPT's iteration limit")
    tol: float = setting(1e-8, "", "IPOPT's convergence tolerance")

    def __post_init__(self) -> None:
        if self.plan_start is not None:   # (a file's list of numbers: a tuple of floats)
            start = _floats(self.plan_start)
            need(self, "plan_start", start is not None
                 and (_unset(start) or all(math.isfinite(v) for v in start)),
                 "finite numbers (one per state entry), or NaN for the plant's start")
            object.__setattr__(self, "plan_start", start)
        need(self, "objective", self.objective in OBJECTIVES, "one of " + ", ".join(OBJECTIVES))
        need(self, "horizon", math.isfinite(self.horizon) and 0.1 <= self.horizon <= 30.0,
             "a number of seconds in [0.1, 30]")
        need(self, "knots", _integer(self.knots) and 4 <= self.knots <= 1000,
             "an integer in 4…1000")
        check_positive(self, ("effort_weight",), or_zero=True)
        check_positive(self, ("u1_max", "u2_max", "rail_max"), inf="inf for none")
        need(self, "limit_margin", math.isfinite(self.limit_margin) and 0 < self.limit_margin <= 1,
             "a number in (0, 1]")
        need(self, "th1_max", self.th1_min < self.th1_max, f"> th1_min = {self.th1_min}")
        need(self, "run_duration", math.isfinite(self.run_duration)
             and self.run_duration >= self.horizon,
             f"a number of seconds ≥ horizon = {self.horizon:g}")
        need(self, "objective", self.objective != "time" or (math.isfinite(self.u1_max)
                                                           and math.isfinite(self.u2_max)),
             "'effort' when u1_max or u2_max is inf (without input limits a swing-up has no "
             "minimum time)")
        need(self, "max_iter", _integer(self.max_iter) and self.max_iter >= 1, "an integer ≥ 1")
        need(self, "tol", math.isfinite(self.tol) and 0 < self.tol < 1, "a number in (0, 1)")


def _floats(value) -> tuple | None:
    """``value`` as a tuple of floats, or None if it is not a sequence of numbers (text and bytes
    are not, though Python would iterate them)."""
    if isinstance(value, (str, bytes, bytearray)):
        return None
    try:
        return tuple(float(v) for v in value)
    except (TypeError, ValueError):
        return None


def _unset(start) -> bool:
    """``plan_start`` left at its default (None, or NaN throughout: the declaration's fill)."""
    return start is None or all(isinstance(v, float) and math.isnan(v) for v in start)


#: the tracker's and the catch's (Q, R) diagonals where they are not the plant's Bryson weights:
#: the pendubot's under the dfki rules, chosen by robustness v2 among 17 weightings (Bryson's ×
#: R 1/36 … 100, the rates' weights × 0.1 … 100, the catch's R apart; docs/generalization.md)
TRACKER_WEIGHTS = {"pendubot": ((25.0, 2.5, 25.0, 0.4), (10.0,))}


def _weights(plant, s: TrajoptSettings):
    """(Q, R) of the tracker and the catch: the settings' ``q``, ``r``, else (None or all −1)
    :data:`TRACKER_WEIGHTS` or the plant's Bryson weights (the DIPC's: the paper's
    supervisor's)."""
    q, r = catch_weights(plant, s.q, s.r, TRACKER_WEIGHTS.get(plant.name))
    if q.shape != (plant.n_state,) or np.any(q < 0):
        raise field_error(ConfigError, "q", list(s.q), f"{plant.n_state} numbers ≥ 0, or −1 for "
                          "the plant's weights")
    if r.shape != (plant.n_input,) or np.any(r <= 0):
        raise field_error(ConfigError, "r", list(s.r), f"{plant.n_input} numbers > 0, or −1 for "
                          "the plant's weights")
    return np.diag(q), np.diag(r)


def resolved(plant, s: TrajoptSettings) -> TrajoptSettings:
    """The settings made concrete: objective ``auto`` ``dfki`` on a plant of one input (the dfki
    leaderboard's pendubot), else ``effort``; an unset ``plan_start`` the plant's start (one
    line if a set one's size is not the plant's state's)."""
    if s.objective == "auto":
        s = dataclasses.replace(s, objective="dfki" if plant.n_input == 1 else "effort")
    if _unset(s.plan_start):
        s = dataclasses.replace(s, plan_start=tuple(float(v) for v in plant.start))
    if len(s.plan_start) != plant.n_state:
        raise field_error(ConfigError, "plan_start", list(s.plan_start),
                          f"{plant.n_state} finite numbers (one per state entry of the {plant.name})")
    return s


# --------------------------------------------------------------------------- the plan

@dataclass
class Plan:
    """A solved (or failed) collocation problem: ``t`` (P,), ``states`` (P, states),
    ``inputs`` (P, inputs) at the points, the length ``T``, ``solved`` (IPOPT converged), ``status`` (IPOPT's
    return status), ``solve_time`` [s] (building and solving the NLP), ``iterations``,
    ``cost``, ``key`` (the cache key) and ``loaded`` (read from the cache, not solved)."""

    t: np.ndarray
    states: np.ndarray
    inputs: np.ndarray
    T: float
    solved: bool
    status: str
    solve_time: float
    iterations: int
    cost: float
    key: str = ""
    loaded: bool = False

    def defects(self, params, chain_name: str = "dipc") -> np.ndarray:
        """The Hermite–Simpson defects of the plan (knots × 2n), evaluated again with the
        CasADi dynamics."""
        f = casadi_dynamics(chain_name)
        p = np.asarray(params.as_array(), dtype=float)
        fx = np.array(f.map(self.t.shape[0])(self.states.T, self.inputs.T, p))
        n = (self.t.shape[0] - 1) // 2
        return np.array([np.concatenate(_defects(self.states.T, fx, self.T / n, k))
                         for k in range(n)])


def _defects(X, F, h, k: int):
    """The two Hermite–Simpson defects of interval k (module docstring), states X and their
    derivatives F (states × points; NumPy arrays or CasADi expressions)."""
    i, m, j = 2 * k, 2 * k + 1, 2 * k + 2
    return (X[:, j] - X[:, i] - h / 6 * (F[:, i] + 4 * F[:, m] + F[:, j]),
            X[:, m] - 0.5 * (X[:, i] + X[:, j]) - h / 8 * (F[:, i] - F[:, j]))


def end_state(plant, start) -> np.ndarray:
    """Upright at rest, each angle at the multiple of 2π of the target nearest the start's."""
    tgt = np.array(plant.state.target, dtype=float)
    s = np.asarray(start, dtype=float)
    for i, is_angle in enumerate(plant.state.angles):
        if is_angle:
            tgt[i] += 2 * math.pi * round((s[i] - tgt[i]) / (2 * math.pi))
    return tgt


def plan_limits(s: TrajoptSettings) -> dict:
    """The bounds the plan keeps: ``limit_margin`` times the box's input limits and rail, and
    the θ1 interval shrunk about its centre by the same factor (a one-sided or no limit stays)."""
    m = s.limit_margin
    lo, hi = s.th1_min, s.th1_max
    if math.isfinite(lo) and math.isfinite(hi):
        c, w = 0.5 * (lo + hi), 0.5 * (hi - lo)
        lo, hi = c - m * w, c + m * w
    return {"u1_max": m * s.u1_max, "u2_max": m * s.u2_max, "rail_max": m * s.rail_max,
            "th1_min": lo, "th1_max": hi}


def _solve(plant, params, s: TrajoptSettings, rate: float) -> Plan:
    """The collocation problem of the module docstring, solved with IPOPT from the straight
    line between start and end. A minimum-time problem that this fails (IPOPT can declare a
    feasible problem locally infeasible from that guess: the restricted box from the paper's
    start) is solved again from the minimum-effort plan of the same horizon, if that one solves.
    The ``dfki`` objective is solved first with each tanh(π·c/n) replaced by its slope at 0,
    π·c/n, and then from that plan as it is. The solve time is the sum of the solves."""
    if s.objective == "dfki":
        first = _nlp(plant, params, s, rate, linear=True)
        second = _nlp(plant, params, s, rate, guess=first if first.solved else None)
        second.solve_time += first.solve_time
        return second
    first = _nlp(plant, params, s, rate)
    if s.objective != "time" or first.solved:
        return first
    effort = _nlp(plant, params, dataclasses.replace(s, objective="effort"), rate)
    spent = first.solve_time + effort.solve_time
    if not effort.solved:
        first.solve_time = spent
        return first
    second = _nlp(plant, params, s, rate, guess=effort)
    second.solve_time += spent
    second.status += " (warm-started from the minimum-effort plan after " + first.status + ")"
    return second


def _simpson(ca, v, h):
    """∫ v dt over the plan by Simpson's rule on its points (spaced h/2; v a row of them)."""
    w = np.ones(v.shape[1])
    w[1::2] = 4.0
    w[2:-1:2] = 2.0
    return h / 6 * ca.dot(ca.DM(w), v.T)


def plan_criteria(plant, params, X, U, T, rate: float, duration: float) -> dict:
    """The dfki criteria (:data:`dipc.dfki.NORMS`'s keys) of a run that follows the plan
    (CasADi expressions of its points X, U and length T) and then rests upright until
    ``duration``: swing-up time ∫ ½(1 + tanh((h* − h)/w)) dt, the time the tip height h spends
    below the rules' h* = 0.9·Σl (:data:`dipc.dfki.HEIGHT_FRACTION`; the rules' swing-up time
    where the tip, once above, stays there; w = :data:`TIP_WIDTH`); energy ∫ Σ|q̇_a·u| dt over the actuated coordinates (the
    |·| smoothed by :data:`ENERGY_EPS`); input cost ∫ uᵀu dt; velocity cost ∫ q̇ᵀq̇ dt (Simpson);
    smoothness std(Δu) over the run's duration·rate samples, Δu ≈ u̇/rate:
    √(Σ (ΔU)²·(2/h)/rate / (duration·rate)) over the points (the mean of Δu, (u_end − u_0)/N,
    is left out), the rest at upright adding nothing."""
    import casadi as ca

    from ..dfki import HEIGHT_FRACTION

    pts = X.shape[1]
    h = T / ((pts - 1) // 2)
    p = np.asarray(params.as_array(), dtype=float)
    top = HEIGHT_FRACTION * sum(v for k, v in params.as_dict().items() if k[0] == "l" and k[1:].isdigit())
    tip = casadi_tip_height(plant.name).map(pts)(X, p)
    rates = X[1::2, :]
    power = sum(ca.sqrt((X[a + 1, :] * U[i, :]) ** 2 + ENERGY_EPS ** 2)
                for i, a in enumerate(plant.actuated))
    du = U[:, 1:] - U[:, :-1]
    n_samples = duration * rate
    below = 0.5 * (1.0 + ca.tanh((top - tip) / TIP_WIDTH))
    return {"swingup_time": _simpson(ca, below, h), "energy": _simpson(ca, power, h),
            "input_cost": _simpson(ca, ca.sum1(U * U), h),
            "smoothness": ca.sqrt(ca.sumsqr(du) * (2.0 / h) / rate / n_samples + 1e-12),
            "velocity_cost": _simpson(ca, ca.sum1(rates * rates), h)}


def _objective(plant, params, s: TrajoptSettings, X, U, T, rate: float, linear: bool):
    """The NLP's objective of the module docstring (``linear``: dfki's terms at their slope)."""
    import casadi as ca

    from ..dfki import NORMS

    _, r = _weights(plant, s)
    if s.objective == "dfki":
        c = plan_criteria(plant, params, X, U, T, rate, s.run_duration)
        arg = [math.pi * c[k] / n for k, n in NORMS.items()]
        return sum(arg) if linear else sum(ca.tanh(a) for a in arg)
    h = T / s.knots
    effort = _simpson(ca, ca.sum1(U * (np.diag(r)[:, None] * U)), h)   # ∫uᵀRu dt
    return T + s.effort_weight * effort if s.objective == "time" else effort


def _bounds(opti, plant, s: TrajoptSettings, X, U) -> None:
    """The box's limits on the plan (:func:`plan_limits`): the inputs everywhere, the rail and
    joint 1 from the first point after the start (a start may lie in the margin)."""
    lim = plan_limits(s)
    for row, v in enumerate((lim["u1_max"], lim["u2_max"])[:plant.n_input]):
        if math.isfinite(v):
            opti.subject_to(opti.bounded(-v, U[row, :], v))
    if "rail" in plant.limits and math.isfinite(lim["rail_max"]):
        j = plant.limits["rail"]
        opti.subject_to(opti.bounded(-lim["rail_max"], X[j, 1:], lim["rail_max"]))
    j = plant.limits.get("joint1")
    if j is not None and math.isfinite(lim["th1_min"]):
        opti.subject_to(X[j, 1:] >= lim["th1_min"])
    if j is not None and math.isfinite(lim["th1_max"]):
        opti.subject_to(X[j, 1:] <= lim["th1_max"])


def _nlp(plant, params, s: TrajoptSettings, rate: float, guess: Plan | None = None,
         linear: bool = False) -> Plan:
    """One IPOPT solve of the collocation problem (``guess``: a plan to start from)."""
    ca, _ = _require()
    f = casadi_dynamics(plant.name)
    n, ns, nu = s.knots, plant.n_state, plant.n_input
    pts = 2 * n + 1
    x0 = np.asarray(s.plan_start, dtype=float)
    xf = end_state(plant, x0)
    t0 = time.perf_counter()
    opti = ca.Opti()
    X = opti.variable(ns, pts)
    U = opti.variable(nu, pts)
    if s.objective in ("time", "dfki"):
        T = opti.variable()
        opti.subject_to(opti.bounded(0.05 * s.horizon, T, s.horizon))
        opti.set_initial(T, s.horizon if guess is None else guess.T)
    else:
        T = s.horizon
    F = f.map(pts)(X, U, np.asarray(params.as_array(), dtype=float))
    h = T / n
    for k in range(n):
        for d in _defects(X, F, h, k):
            opti.subject_to(d == 0)
    opti.minimize(_objective(plant, params, s, X, U, T, rate, linear))
    opti.subject_to(X[:, 0] == x0)
    opti.subject_to(X[:, -1] == xf)
    opti.subject_to(U[:, -1] == 0)
    _bounds(opti, plant, s, X, U)
    # initial guess: the straight line from start to end, at rest inputs zero
    a = np.linspace(0.0, 1.0, pts)
    line = x0[:, None] * (1 - a) + xf[:, None] * a
    line[1::2] = ((xf - x0) / s.horizon)[0::2, None]
    opti.set_initial(X, line if guess is None else guess.states.T)
    opti.set_initial(U, 0.0 if guess is None else guess.inputs.T)
    opti.solver("ipopt", {"expand": True, "print_time": False},
                {"print_level": 0, "sb": "yes", "max_iter": s.max_iter, "tol": s.tol})
    try:
        sol = opti.solve()
        val, stats = sol.value, sol.stats()
    except RuntimeError:
        val, stats = opti.debug.value, opti.debug.stats()
    elapsed = time.perf_counter() - t0
    big_t = float(val(T)) if s.objective != "effort" else float(T)
    return Plan(t=np.linspace(0.0, big_t, pts), states=np.array(val(X)).reshape(ns, pts).T.copy(),
                inputs=np.array(val(U)).reshape(nu, pts).T.copy(), T=big_t,
                solved=bool(stats.get("success", False)),
                status=str(stats.get("return_status", "unknown")), solve_time=elapsed,
                iterations=int(stats.get("iter_count", -1)), cost=float(val(opti.f)))


# --------------------------------------------------------------------------- the cache

def cache_dir() -> Path:
    """``DIPC_TRAJOPT_CACHE``, else ``$XDG_CACHE_HOME/dipc/trajopt`` (``~/.cache`` if unset)."""
    env = os.environ.get("DIPC_TRAJOPT_CACHE")
    if env:
        return Path(env).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base).expanduser() / "dipc" / "trajopt"


#: the settings that shape the tracker, not the plan (the file keeps the plan alone)
TRACKER_SETTINGS = ("q", "r", "catch_r")


def _plan_settings(s: TrajoptSettings) -> dict:
    return {k: v for k, v in values_of(s).items() if k not in TRACKER_SETTINGS}


def cache_key(plant, params, s: TrajoptSettings, rate: float) -> str:
    """SHA-256 of everything that makes a plan (module docstring): not the tracker's Q (its
    gains are computed from the plan at every load), R where an objective weighs the inputs
    by it (``effort``, ``time``), the control rate where the ``dfki`` objective's smoothness
    counts its samples."""
    _, r = _weights(plant, s)
    dfki = s.objective == "dfki"
    data = {"format": FORMAT, "plant": plant.name, "rate": float(rate) if dfki else None,
            "params": dict(zip(plant.param_fields, [float(v) for v in params.as_array()], strict=True)),
            "settings": _plan_settings(s), "r": None if dfki else np.diag(r).tolist()}
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()


#: a plan file's entries of the :class:`Plan` beside its arrays, each with its type
PLAN_FIELDS = {"T": float, "solved": bool, "status": str, "solve_time": float, "iterations": int,
               "cost": float}


def _plan_json(pl: Plan, s: TrajoptSettings, plant) -> str:
    return json.dumps({"kind": KIND, "format": FORMAT, "key": pl.key, "plant": plant.name,
                       "settings": _plan_settings(s), **{k: getattr(pl, k) for k in PLAN_FIELDS},
                       "states": pl.states.tolist(), "inputs": pl.inputs.tolist()},
                      indent=0) + "\n"


def _load(path: Path, key: str, pts: int, ns: int, nu: int):
    """The plan of a cache file, or raise ValueError saying what is wrong with it."""
    data = json.loads(path.read_text(encoding="utf-8"))
    if not isinstance(data, dict) or data.get("kind") != KIND:
        raise ValueError("not a trajopt plan")
    if data.get("format") != FORMAT or data.get("key") != key:
        raise ValueError("a plan of another key or format")
    x = np.asarray(data["states"], dtype=float)
    u = np.asarray(data["inputs"], dtype=float)
    big_t = float(data["T"])
    if x.shape != (pts, ns) or u.shape != (pts, nu):
        raise ValueError("arrays of the wrong shape")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(u)) and math.isfinite(big_t) and big_t > 0):
        raise ValueError("non-finite values")
    return Plan(t=np.linspace(0.0, big_t, pts), states=x, inputs=u, key=key, loaded=True,
                **{k: kind(data[k]) for k, kind in PLAN_FIELDS.items()})


def planned(plant, params, s: TrajoptSettings, rate: float = 1000.0):
    """(plan, TVLQR gains (P, inputs, states)): the plan from the cache, or solved and cached;
    the gains computed from it (:func:`tvlqr`, with the settings' Q and R)."""
    s = resolved(plant, s)
    key = cache_key(plant, params, s, rate)
    path = cache_dir() / f"plan-{key[:32]}.json"
    if path.is_file():
        try:
            pl = _load(path, key, 2 * s.knots + 1, plant.n_state, plant.n_input)
        except (OSError, ValueError, KeyError, TypeError) as exc:
            warnings.warn(f"trajopt cache file {path}: unreadable ({exc}); solved again, the file "
                          "left as it is (delete it to cache the new plan)", DipcWarning, stacklevel=3)
        else:
            return pl, tvlqr(plant, params, pl, s)
    pl = _solve(plant, params, s, rate)
    pl.key = key
    if not path.exists():   # (a damaged file is left as it is)
        from .._util.outdir import write_text  # in one step, never over an existing file

        try:
            write_text(path, _plan_json(pl, s, plant))
        except (OSError, ConfigError) as exc:
            warnings.warn(f"trajopt cache {path.parent}: not written ({exc})", DipcWarning,
                          stacklevel=2)
    return pl, tvlqr(plant, params, pl, s)


# --------------------------------------------------------------------------- the tracker

def tvlqr(plant, params, pl: Plan, s: TrajoptSettings) -> np.ndarray:
    """K(t) (P × inputs × states) at the plan's points: the Riccati equation backwards from the
    continuous LQR's P at upright, A and B from the plant's linearization along the plan."""
    import scipy.integrate
    import scipy.linalg

    q, r = _weights(plant, s)
    ns = plant.n_state
    ri = np.linalg.inv(r)
    ab = [plant.linearize(x, u, params) for x, u in zip(pl.states, pl.inputs, strict=True)]
    a_pts, b_pts = (np.array(m) for m in zip(*ab, strict=True))
    a_up, b_up = plant.linearize(plant.state.target, None, params)
    p_end = scipy.linalg.solve_continuous_are(a_up, b_up, q, r)
    t = pl.t

    def interp(arr, tt):
        tt = min(max(tt, 0.0), t[-1])
        i = min(int(tt / t[-1] * (len(t) - 1)), len(t) - 2)
        w = (tt - t[i]) / (t[i + 1] - t[i])
        return (1 - w) * arr[i] + w * arr[i + 1]

    def rhs(tt, pv):
        p = pv.reshape(ns, ns)
        a, b = interp(a_pts, tt), interp(b_pts, tt)
        dp = -(a.T @ p + p @ a - p @ b @ ri @ b.T @ p + q)
        return (0.5 * (dp + dp.T)).ravel()

    sol = scipy.integrate.solve_ivp(rhs, (t[-1], 0.0), p_end.ravel(), t_eval=t[::-1],
                                    rtol=1e-8, atol=1e-8, max_step=(t[1] - t[0]))
    if not sol.success or sol.y.shape[1] != len(t):
        raise ConfigError(f"trajopt: the TVLQR's Riccati equation did not integrate ({sol.message})")
    ps = sol.y.T[::-1].reshape(-1, ns, ns)
    return np.array([ri @ b.T @ p for b, p in zip(b_pts, ps, strict=True)])


# --------------------------------------------------------------------------- the controller

class Trajopt(KernelFace):
    """The plan tracked by the TVLQR (mode ``track``), then the LQR (mode ``balance``).
    ``plan``, ``gains``, ``catch`` (the :class:`~dipc.controllers.lqr.LQR`)."""

    mode_names = MODE_NAMES

    def __init__(self, plant, params=None, settings: TrajoptSettings | None = None,
                 control_rate: float = 1000.0):
        from ..plants.chain import SHIPPED
        from .lqr import LQR

        if plant.name not in SHIPPED or plant.n_input not in kern.STEPS:
            raise field_error(ConfigError, "plant", plant.name, "a chain of dipc.plants.chain "
                              "with 1 or 2 inputs (the DIPC, the pendubot, the acrobot)")
        s = resolved(plant, TrajoptSettings() if settings is None else settings)
        if s.objective == "dfki" and plant.n_input != 1:
            raise field_error(ConfigError, "objective", "dfki", "used on a plant of one input "
                              "(the dfki rules' pendubot)")
        q, r = _weights(plant, s)
        if not unset_weights(s.catch_r):
            r = _weights(plant, dataclasses.replace(s, r=s.catch_r))[1]
        self.plant = plant
        self.params = plant.params if params is None else params
        self.settings_ = s
        self.catch = LQR(plant, params=self.params, q=np.diag(q), r=np.diag(r),
                         control_rate=control_rate)
        self.plan, self.gains = planned(plant, self.params, s, control_rate)
        ref = np.concatenate([self.plan.states, self.plan.inputs,
                              self.gains.reshape(len(self.plan.t), -1)], axis=1)
        head = [len(self.plan.t), self.plan.T, 1.0 if self.plan.solved else 0.0,
                self.plan.solve_time, plant.n_state, plant.n_input]
        config = np.concatenate([head, ref.ravel(), self.catch.K.ravel(), self.catch.equilibrium,
                                 np.array(plant.state.angles, dtype=float), self.catch.u_eq])
        self._bind((kern.prepare, kern.reset, kern.STEPS[plant.n_input]), config, kern.N_MEM,
                   kern.M_MODE, kern.BALANCE, {"solve_time": kern.M_SOLVE_TIME,
                                               "plan_found": kern.M_SOLVED,
                                               "plan_start_error": kern.M_START_ERROR})

    def settings(self) -> dict:
        return {"type": "trajopt", **values_of(self.settings_),
                **{k: getattr(self.plan, k) for k in ("T", "solved", "status", "solve_time",
                                                      "loaded", "key")}}


def make(plant, params=None, control_rate=1000.0, **settings):
    """The registry's ``trajopt`` (:class:`Trajopt`)."""
    return Trajopt(plant, params, TrajoptSettings(**settings), control_rate=control_rate)
