"""The ``trajopt`` baseline: its CasADi dynamics, its plans, its closed loop and its cache.

Truth is independent of the plan: the plant's numba ``deriv`` (what the simulator integrates)
checks the CasADi dynamics and the plan's collocation defects, the plant's own RK4 replays the
plan's inputs open loop, the closed loop's record says whether it balanced and within which
limits, and the solver is replaced by one that fails to show that a cache hit does not solve.
"""

from __future__ import annotations

import json
import math
import sys
import warnings

import numpy as np
import pytest

pytest.importorskip("casadi")

import dipc  # noqa: E402
from dipc import benchmark as B  # noqa: E402
from dipc.boxes import NAMED_STARTS  # noqa: E402
from dipc.controllers import trajopt as T  # noqa: E402
from dipc.controllers._trajopt_kernels import lagrange  # noqa: E402
from dipc.errors import ConfigError, DipcWarning  # noqa: E402
from dipc.runs import RunSettings, simulate_plant  # noqa: E402

PL = dipc.plant("dipc")
HALF_PI = 0.5 * math.pi
PAPER_BOX = {"u1_max": 22.3, "u2_max": 6.35, "rail_max": 0.3}


pytestmark = pytest.mark.usefixtures("own_trajopt_cache")   # its plans solved once, in a cache of its own


def test_casadi_dynamics_equal_the_plants_deriv(rng):
    """The dynamics converted from the SymPy chain equal the plant's hand-written kernels
    (another derivation of the same equations) on random states and inputs, also with rail
    friction and other parameters."""
    f = T.casadi_dynamics("dipc")
    for params in (PL.params, PL.params.replace(b0=0.7, m2=0.15, d1=0.2)):
        p = params.as_array()
        for _ in range(200):
            s = np.concatenate([rng.uniform(-1, 1, 1), rng.uniform(-3, 3, 1), rng.uniform(-4, 4, 1),
                                rng.uniform(-8, 8, 1), rng.uniform(-4, 4, 1), rng.uniform(-12, 12, 1)])
            u = rng.uniform(-30, 30, 2)
            got = np.array(f(s, u, p)).ravel()
            want = PL.derivative(s, u, params)
            assert np.max(np.abs(got - want) / (1.0 + np.abs(want))) <= 1e-9


def _plan(**kw):
    s = T.TrajoptSettings(**kw)
    return T.planned(PL, PL.params, s)


def _at(plan, t):
    """(state, inputs) of the plan at t: the quadratic through each interval's three points."""
    n = (len(plan.t) - 1) // 2
    x = t / plan.T * n
    k = min(int(x), n - 1)
    w = lagrange(x - k)
    i = 2 * k
    pick = lambda a: w[0] * a[i] + w[1] * a[i + 1] + w[2] * a[i + 2]  # noqa: E731
    return pick(plan.states), pick(plan.inputs)


@pytest.mark.parametrize("start", ["paper", "hanging"])
def test_plan_satisfies_the_plants_equations(start):
    """The Hermite–Simpson defects computed here with the plant's numba derivative are at the
    solver's tolerance, the plan goes from the start to upright at rest, and the plant's own
    RK4 driven open loop by the plan's inputs (the quadratic through each interval's points, as
    the tracker reads them) stays within 0.01 of the planned x, θ1, θ2 for 0.25 s, while the
    same plant with no inputs leaves them more than ten times farther."""
    plan, _ = _plan(plan_start=NAMED_STARTS[start], knots=30)
    assert plan.solved, plan.status
    x, u = plan.states, plan.inputs
    fx = np.array([PL.derivative(s, v) for s, v in zip(x, u, strict=True)])
    h = plan.T / 30
    for k in range(30):
        i, m, j = 2 * k, 2 * k + 1, 2 * k + 2
        assert np.max(np.abs(x[j] - x[i] - h / 6 * (fx[i] + 4 * fx[m] + fx[j]))) < 1e-7
        assert np.max(np.abs(x[m] - (x[i] + x[j]) / 2 - h / 8 * (fx[i] - fx[j]))) < 1e-7
    assert np.allclose(x[0], NAMED_STARTS[start], atol=1e-9)
    assert np.allclose(x[-1], PL.state.target, atol=1e-9) and np.allclose(u[-1], 0.0, atol=1e-9)
    k, p = PL.k, tuple(PL.params.as_array())

    def replay(inputs):
        s, err, dt = tuple(x[0]), 0.0, 1e-3
        for i in range(250):
            s = k.rk4_step(p, s, tuple(inputs(i * dt)), dt)
            ref, _ = _at(plan, (i + 1) * dt)
            err = max(err, float(np.max(np.abs(np.array(s)[[0, 2, 4]] - ref[[0, 2, 4]]))))
        return err

    err = replay(lambda t: _at(plan, t)[1])
    assert err < 1e-2   # rad or m, at 30 knots (h = 83 ms); the zero-input drift for scale:
    assert replay(lambda t: (0.0, 0.0)) > 10 * err


@pytest.mark.parametrize("start", ["paper", "hanging"])
def test_closed_loop_balances_in_the_ideal_box(start):
    """Default settings, the ideal box, 10 s: balanced at the end (the plant's success test),
    tracking until the plan's end, then the LQR (the modes on record), and the plan found."""
    traj = simulate_plant(PL, "trajopt", NAMED_STARTS[start], 10.0,
                          controller_settings_={"plan_start": list(NAMED_STARTS[start])})
    m = traj.scenario["metrics"]
    assert m["success"] and traj.stop_reason == "duration"
    assert m["plan_found"] == 1.0 and m["solve_time"] > 0 and m["plan_start_error"] < 1e-9
    names = [e.data["mode"] for e in traj.events if e.name == "mode"]
    assert names == ["track", "balance"]
    switch = [e.time for e in traj.events if e.name == "mode"][1]
    horizon = T.TrajoptSettings().horizon
    assert horizon <= switch <= horizon + 1e-3 + 1e-9
    # it swings up: from hanging, link 1 passes π/2 after starting at −π/2
    assert np.max(traj.states[:, 2]) > HALF_PI - 0.5


@pytest.mark.parametrize("start", ["paper", "hanging"])
def test_minimum_time_plan_keeps_the_paper_box_and_its_run_balances(start):
    """Minimum time in the paper's box: the plan is shorter than the effort plan's fixed
    horizon, its inputs and cart stay inside the margin of the limits and reach it (the limits
    are active, so the check is not empty), and the closed loop in that box balances with
    |u| and |x| within the box's limits in the record."""
    plan, _ = _plan(plan_start=NAMED_STARTS[start], objective="time", horizon=5.0, **PAPER_BOX)
    assert plan.solved, plan.status
    lim = T.plan_limits(T.TrajoptSettings(objective="time", **PAPER_BOX))
    peak = np.max(np.abs(plan.inputs), axis=0)
    assert peak[0] <= lim["u1_max"] + 1e-6 and peak[1] <= lim["u2_max"] + 1e-6
    assert np.max(np.abs(plan.states[:, 0])) <= lim["rail_max"] + 1e-6
    assert peak[0] > 0.99 * lim["u1_max"] or peak[1] > 0.99 * lim["u2_max"]
    assert plan.T < T.TrajoptSettings().horizon
    rs = RunSettings(u_max=(22.3, 6.35), rail=0.3)
    traj = simulate_plant(PL, "trajopt", NAMED_STARTS[start], 10.0, settings=rs,
                          controller_settings_={"plan_start": list(NAMED_STARTS[start]),
                                                "objective": "time", "horizon": 5.0, **PAPER_BOX})
    assert traj.scenario["metrics"]["success"], traj.stop_reason
    assert np.max(np.abs(traj.inputs[:, 0])) <= 22.3 + 1e-9
    assert np.max(np.abs(traj.inputs[:, 1])) <= 6.35 + 1e-9
    assert np.max(np.abs(traj.states[:, 0])) <= 0.3


def test_a_cache_hit_does_not_solve_and_a_damaged_file_is_solved_again(monkeypatch, tmp_path):
    """The second plan of the same key comes from the file (the solver, replaced by one that
    fails, is not called) and equals the first; another start is another key; a damaged file
    gives a warning and a new solve, and is left as it was (never overwritten unasked)."""
    monkeypatch.setenv("DIPC_TRAJOPT_CACHE", str(tmp_path / "c"))
    kw = {"plan_start": NAMED_STARTS["paper"], "knots": 12, "horizon": 3.0}
    first, g1 = _plan(**kw)
    assert not first.loaded and first.solved
    files = list((tmp_path / "c").glob("plan-*.json"))
    assert len(files) == 1
    real = T._solve

    def refuse(*a, **k):
        raise AssertionError("solved although the plan is cached")

    monkeypatch.setattr(T, "_solve", refuse)
    again, g2 = _plan(**kw)
    assert again.loaded and again.solve_time == first.solve_time
    assert np.array_equal(again.states, first.states) and np.array_equal(g1, g2)
    with pytest.raises(AssertionError, match="solved although"):
        _plan(**{**kw, "plan_start": NAMED_STARTS["hanging"]})
    monkeypatch.setattr(T, "_solve", real)
    files[0].write_text("{not json")
    with pytest.warns(DipcWarning, match="unreadable"):
        third, _ = _plan(**kw)
    assert not third.loaded and third.solved
    assert files[0].read_text() == "{not json"
    data = json.loads(json.dumps({"kind": T.KIND}))   # ours in kind, but not of this key
    files[0].write_text(json.dumps(data))
    with pytest.warns(DipcWarning, match="another key"):
        _plan(**kw)


def test_missing_casadi_is_one_line_naming_the_extra(monkeypatch, tmp_path):
    monkeypatch.setenv("DIPC_TRAJOPT_CACHE", str(tmp_path / "empty"))
    monkeypatch.setitem(sys.modules, "casadi", None)
    T.casadi_dynamics.cache_clear()
    try:
        with pytest.raises(ConfigError) as exc:
            T.make(PL, plan_start=NAMED_STARTS["paper"], knots=8)
    finally:
        T.casadi_dynamics.cache_clear()
    msg = str(exc.value)
    assert "\n" not in msg and "pip install 'dipc[trajopt]'" in msg and "casadi" in msg


@pytest.mark.parametrize("kw, field", [
    ({"objective": "fast"}, "objective"), ({"objective": "time"}, "objective"),
    ({"knots": 2}, "knots"), ({"horizon": -1.0}, "horizon"), ({"limit_margin": 1.5}, "limit_margin"),
    ({"th1_min": 2.0, "th1_max": 1.0}, "th1_max"), ({"plan_start": (0.0, math.nan)}, "plan_start"),
    ({"run_duration": 1.0}, "run_duration")])
def test_bad_settings_are_one_line_naming_the_field(kw, field):
    with pytest.raises(ConfigError) as exc:
        T.TrajoptSettings(**kw)
    assert str(exc.value).startswith(field + " = ") and "\n" not in str(exc.value)


@pytest.mark.parametrize("plant, kw, field", [
    ("dipc", {"plan_start": (0.0,) * 5}, "plan_start"),
    ("pendubot", {"plan_start": NAMED_STARTS["paper"]}, "plan_start"),
    ("dipc", {"objective": "dfki"}, "objective"), ("triple", {}, "plant"),
    ("triple", {"plan_start": (0.0,) * 4}, "plant")])
def test_settings_that_do_not_fit_the_plant_are_one_line_before_any_solve(plant, kw, field, monkeypatch):
    """A start of another plant's size, dfki's one-input objective on the DIPC, a plant of
    three inputs: refused by name before the solver runs (the plant first, whatever the start)."""
    monkeypatch.setattr(T, "_solve", lambda *a, **k: pytest.fail("solved"))
    with pytest.raises(ConfigError) as exc:
        T.make(dipc.plant(plant), **kw)
    assert str(exc.value).startswith(field + " = ") and "\n" not in str(exc.value)


def test_the_benchmark_gives_a_planner_its_box_and_start_and_reports_its_solve_time():
    """The box's rail and θ1 range and each run's start reach a controller that declares them
    (not one that does not), and the leaderboard's solve_time_median is the median of the
    runs' solve times, — for a controller without any."""
    lim = {"u1_max": 22.3, "u2_max": 6.35, "rail": 0.15, "th1_limits": (1.2, 1.9)}
    assert B._limits_settings("trajopt", lim) == {"u1_max": 22.3, "u2_max": 6.35, "rail_max": 0.15,
                                                  "th1_min": 1.2, "th1_max": 1.9}
    assert "rail_max" not in B._limits_settings("albahkali", lim)
    starts = np.array([NAMED_STARTS["paper"], NAMED_STARTS["hanging"]])
    assert np.array_equal(B._start_settings("trajopt", starts)["plan_start"], starts)
    assert B._start_settings("energy", starts) == {}
    keys = ("swingup_time", "energy", "max_abs_u_u1", "max_abs_u_u2", "max_cart_travel",
            "max_th1_dev", "input_cost", "integrated_abs_u_u1", "integrated_abs_u_u2",
            "smoothness_u1", "smoothness_u2", "velocity_cost", "step_time", "step_time_gross")
    base = {"success": 1.0, "score": 0.5, **dict.fromkeys(keys, math.nan)}
    rows = [dict(base, solve_time=v) for v in (1.0, 4.0, 2.0)]
    assert B.leaderboard_row("x", "ideal", rows)["solve_time_median"] == 2.0
    assert math.isnan(B.leaderboard_row("y", "ideal", [dict(base)])["solve_time_median"])
    assert "trajopt" in B.swingup_controllers()


def test_without_its_packages_the_default_benchmark_leaves_it_out(monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "casadi" else real(name, *a))
    assert B.missing_packages("trajopt") == ("casadi",) and B.missing_packages("energy") == ()
    assert "trajopt" not in B.swingup_controllers() and "energy" in B.swingup_controllers()


def test_without_a_plan_the_lqr_runs_from_the_start(monkeypatch):
    """A solve that fails (here: one iteration allowed) is a plan not found: mode balance from
    the first sample and the metric plan_found = 0; the run is what the LQR makes of it."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        traj = simulate_plant(PL, "trajopt", NAMED_STARTS["hanging"], 0.5,
                              controller_settings_={"plan_start": list(NAMED_STARTS["hanging"]),
                                                    "knots": 8, "max_iter": 1})
    m = traj.scenario["metrics"]
    assert m["plan_found"] == 0.0
    assert set(traj.modes.tolist()) == {1}
    assert not m["success"]


def test_a_run_started_elsewhere_than_the_plan_shows_in_its_metric():
    """The plan from the paper's start, the run from hanging: the metric is the largest wrapped
    difference of the two states, computed here."""
    plan_start, run_start = np.array(NAMED_STARTS["paper"]), np.array(NAMED_STARTS["hanging"])
    traj = simulate_plant(PL, "trajopt", run_start, 0.01,
                          controller_settings_={"plan_start": list(plan_start), "knots": 12,
                                                "horizon": 3.0})
    d = plan_start - run_start
    d[[2, 4]] = (d[[2, 4]] + math.pi) % (2 * math.pi) - math.pi
    assert traj.scenario["metrics"]["plan_start_error"] == pytest.approx(np.max(np.abs(d)), abs=1e-9)


# --------------------------------------------------------------------------- the pendubot

PB = dipc.plant("pendubot")
DFKI_RATE = 500.0


def _pendubot_plan():
    """A short plan of the dfki objective (20 knots) in the dfki box's limit, cached per file."""
    from dipc import dfki

    s = T.TrajoptSettings(objective="dfki", knots=20, u1_max=6.0)
    return T.planned(PB, PB.preset(dfki.PRESET), s, DFKI_RATE)


def test_pendubot_plan_meets_the_plants_equations_and_its_criteria_estimate():
    """The dfki plan of the pendubot: its Hermite–Simpson defects, computed here with the
    plant's numba derivative, at the solver's tolerance; hanging to upright at rest within the
    margin of the 6 N·m limit; SciPy's adaptive integrator (a second integrator) driven open
    loop by the plan's inputs follows the planned angles over the first 0.6 s while the
    unforced pendubot does not move; and the criteria the objective estimates
    (:func:`plan_criteria`) agree with dfki's definitions (the tip's swing-up time,
    Σ|Δθ1·τ1|, Στ1²·Δt, std(Δτ1), Σ(θ̇1² + θ̇2²)·Δt) computed here on the plan sampled at
    500 Hz and padded with rest to 10 s."""
    import casadi as ca
    import scipy.integrate

    from dipc import dfki

    params = PB.preset(dfki.PRESET)
    plan, gains = _pendubot_plan()
    assert plan.solved, plan.status
    assert gains.shape == (41, 1, 4) and plan.states.shape == (41, 4) and plan.inputs.shape == (41, 1)
    x, u = plan.states, plan.inputs
    fx = np.array([PB.derivative(s, v, params) for s, v in zip(x, u, strict=True)])
    h = plan.T / 20
    for k in range(20):
        i, m, j = 2 * k, 2 * k + 1, 2 * k + 2
        assert np.max(np.abs(x[j] - x[i] - h / 6 * (fx[i] + 4 * fx[m] + fx[j]))) < 1e-7
        assert np.max(np.abs(x[m] - (x[i] + x[j]) / 2 - h / 8 * (fx[i] - fx[j]))) < 1e-7
    assert np.allclose(x[0], PB.start, atol=1e-9) and np.allclose(x[-1], PB.state.target, atol=1e-9)
    assert np.max(np.abs(u)) <= 0.9 * 6.0 + 1e-6 and abs(u[-1, 0]) < 1e-9

    def follow(inputs, t_end=0.6):
        sol = scipy.integrate.solve_ivp(lambda t, s: PB.derivative(s, inputs(t), params),
                                        (0.0, t_end), x[0], rtol=1e-10, atol=1e-10,
                                        dense_output=True)
        ts = np.linspace(0.0, t_end, 61)
        return max(float(np.max(np.abs(sol.sol(t)[[0, 2]] - _at(plan, t)[0][[0, 2]]))) for t in ts)

    err = follow(lambda t: _at(plan, t)[1])
    assert err < 0.02                      # rad, at 20 knots
    assert follow(lambda t: (0.0,)) > 10 * err
    # the criteria estimate against the rules' sums on the sampled plan
    dt = 1.0 / DFKI_RATE
    ts = np.arange(0.0, 10.0, dt)
    xs = np.array([_at(plan, t)[0] if t < plan.T else PB.state.target for t in ts])
    us = np.array([_at(plan, t)[1][0] if t < plan.T else 0.0 for t in ts])
    want = {"energy": np.sum(np.abs(np.diff(xs[:, 0]) * us[:-1])),
            "input_cost": np.sum(us ** 2) * dt, "smoothness": np.std(np.diff(us)),
            "velocity_cost": np.sum(xs[:-1, 1] ** 2 + xs[:-1, 3] ** 2) * dt}
    got = T.plan_criteria(PB, params, ca.DM(x.T), ca.DM(u.T), plan.T, DFKI_RATE, 10.0)
    # the swing-up time: the rules' on the sampled plan (the tip never rises above 0.9·(l1 + l2)
    # before it stays there, so the time it spends below is that time)
    above = dfki.tip_height(xs, params) > dfki.HEIGHT_FRACTION * (params.l1 + params.l2)
    last_below = np.flatnonzero(~above)[-1]
    assert np.all(above[last_below + 1:]) and np.sum(~above) == last_below + 1
    assert float(got["swingup_time"]) == pytest.approx(ts[last_below + 1], abs=0.02)
    for k, v in want.items():
        assert float(got[k]) == pytest.approx(v, rel=0.03), k


def test_pendubot_tracked_run_swings_up_under_the_dfki_rules():
    """The plan tracked by the TVLQR in the dfki box's loop (500 Hz RK4, |τ1| ≤ 6 N·m, 10 s from
    hanging): dfki's tip-height success, by the plan's end; the loop's own balance test; the
    modes track then balance at the plan's end; the torque inside the limit."""
    from dipc import dfki

    plan, _ = _pendubot_plan()
    traj = dfki.run("trajopt", objective="dfki", knots=20, u1_max=6.0)
    crit = dfki.evaluate(traj, PB.preset(dfki.PRESET))
    assert crit["success"] and crit["swingup_time"] <= plan.T
    assert traj.scenario["metrics"]["success"] and traj.scenario["metrics"]["plan_found"] == 1.0
    assert [e.data["mode"] for e in traj.events if e.name == "mode"] == ["track", "balance"]
    switch = [e.time for e in traj.events if e.name == "mode"][1]
    assert plan.T <= switch <= plan.T + 2.0 / DFKI_RATE
    assert crit["max_abs_tau1"] <= 6.0 + 1e-12


def test_the_pendubot_benchmark_runs_it_with_the_rules_limits():
    """``dipc benchmark --plant pendubot`` lists trajopt (and the DIPC's list still does, without
    the pendubot's impulse); in the dfki box trajopt is given the rules' 6 N·m, the impulse
    controller its box settings alone."""
    from dipc.boxes import load

    assert "trajopt" in B.swingup_controllers("pendubot")
    assert "trajopt" in B.swingup_controllers("dipc") and "impulse" not in B.swingup_controllers("dipc")
    box = load("dfki")
    assert B._rules_settings("trajopt", box) == {"u1_max": 6.0}
    assert B._rules_settings("impulse", box) == dict(box.settings)


@pytest.mark.parametrize("field, value", [("plan_start", "x"), ("plan_start", ["a", 1.0]),
                                          ("plan_start", 5), ("plan_start", b"abcd"),
                                          ("plan_start", (0.0, math.inf, 0.0, 0.0)),
                                          ("effort_weight", True),
                                          ("effort_weight", "0.1"), ("u1_max", True)])
def test_a_bad_setting_is_one_config_error(field, value):
    """A start that is not numbers (bytes are not, though Python iterates them as numbers) or
    not finite, a bool or a string for a number: one ConfigError naming the field (a start of
    letters raised float()'s own ValueError once)."""
    with pytest.raises(dipc.ConfigError, match=f"^{field} = "):
        T.TrajoptSettings(**{field: value})


def test_numpy_numbers_are_numbers_to_the_settings():
    s = T.TrajoptSettings(effort_weight=np.int64(2), u1_max=np.float32(5.0), plan_start=np.zeros(4))
    assert s.effort_weight == 2 and s.u1_max == 5.0 and s.plan_start == (0.0,) * 4
