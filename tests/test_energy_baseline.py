"""The ``energy`` baseline: collocated PFL, link 2's energy and its rate, the Lyapunov property
of the pump (Ẽ2² never grows), its swing-ups from three starts (ideal box), and its settings.

Truth is independent of the controller's formula: the plant's derivative (what the simulator
integrates, or scipy's solve_ivp integrates) gives the accelerations the inputs produce, and
link 2's energy is written here from the parameters, not read from the controller.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import dipc
from dipc.boxes import NAMED_STARTS
from dipc.controllers.energy import EnergySettings, EnergySwing, pfl
from dipc.core.registry import controller_plants
from dipc.runs import build_controller

PL = dipc.plant("dipc")


def _states(rng, n):
    """Random states: anywhere on both circles, cart anywhere within a metre, brisk rates."""
    return np.column_stack([rng.uniform(-1, 1, n), rng.uniform(-3, 3, n),
                            rng.uniform(-math.pi, math.pi, n), rng.uniform(-8, 8, n),
                            rng.uniform(-math.pi, math.pi, n), rng.uniform(-12, 12, n)])


@pytest.mark.parametrize("b0", [0.0, 0.7])
def test_pfl_gives_the_commanded_accelerations(rng, b0):
    """u from the plant's inverse dynamics for (ẍ, θ̈1) = (v1, v2), put into the plant's
    derivative, gives ẍ = v1 and θ̈1 = v2: for commanded pairs and for the law's own."""
    params = PL.params.replace(b0=b0)
    p = params.as_array()
    sw = EnergySwing(PL, params)
    for s in _states(rng, 200):
        v1, v2 = rng.uniform(-50, 50, 2)
        d = PL.derivative(s, pfl(p, tuple(s), v1, v2), params)
        assert d[1] == pytest.approx(v1, abs=1e-9) and d[3] == pytest.approx(v2, abs=1e-9)
        u1, u2, w1, w2, _, _ = sw.law(s)
        d = PL.derivative(s, (u1, u2), params)
        scale = 1.0 + abs(w1) + abs(w2)
        assert abs(d[1] - w1) <= 1e-9 * scale and abs(d[3] - w2) <= 1e-9 * scale


def _energy(s, params):
    return sum(PL.energy(s, params))


def _link2(s, params):
    """(Ẽ2, φ, ω) written here from the parameters: link 2's energy about its pivot, ½·J2·ω² +
    m2·g·d2·sin φ with J2 = I2 + m2·d2² (I2 about its centre of mass), less its upright value."""
    phi, w = s[2] + s[4], s[3] + s[5]
    j2 = params.I2 + params.m2 * params.d2 ** 2
    return 0.5 * j2 * w * w + params.m2 * params.g * params.d2 * (math.sin(phi) - 1.0), phi, w


@pytest.mark.parametrize("b0", [0.0, 0.7])
def test_link2_energy_and_its_rate_under_the_pivot_acceleration(rng, b0):
    """The controller's Ẽ2 (from the plant's energy kernel) is the pivot-frame energy written
    here; and along the plant's own derivative, for any inputs, dE2/dt = m2·d2·ω·(sin φ·ẍ −
    l1·cos θ2·θ̈1 − l1·sin θ2·θ̇1²), the rate the law is designed on (a central difference of
    the test's E2 along the flow)."""
    params = PL.params.replace(b0=b0)
    sw = EnergySwing(PL, params)
    h = 1e-6
    for s in _states(rng, 200):
        want, phi, w = _link2(s, params)
        assert sw.law(s)[4] == pytest.approx(want, abs=1e-12)
        f = PL.derivative(s, tuple(rng.uniform(-30, 30, 2)), params)
        de = (_link2(s + h * f, params)[0] - _link2(s - h * f, params)[0]) / (2 * h)
        rate = params.m2 * params.d2 * w * (math.sin(phi) * f[1] - params.l1 * math.cos(s[4]) * f[3]
                                            - params.l1 * math.sin(s[4]) * s[3] ** 2)
        assert de == pytest.approx(rate, rel=1e-6, abs=1e-6)


def _closed_loop(sw, params, s0, t_end):
    from scipy.integrate import solve_ivp

    def f(t, s):
        return PL.derivative(s, sw.law(s)[:2], params)

    return solve_ivp(f, (0.0, t_end), s0, method="RK45", rtol=1e-10, atol=1e-10, max_step=2e-3,
                     dense_output=False, t_eval=np.linspace(0.0, t_end, 801))


@pytest.mark.parametrize("s0", [(0.0, 0.0, math.pi / 2, 0.0, -2.5, 0.0),      # below: pump up
                                (0.0, 0.0, math.pi / 2, 0.0, -0.3, 9.0)])     # above: brake
def test_the_energy_error_of_link_2_never_grows(s0):
    """The Lyapunov property of the pump (module docstring): link 1 upright at rest, no cart
    terms (kp_x = kd_x = 0), a trajectory of the plant's derivative under the law's inputs
    integrated by scipy's solve_ivp: Ẽ2² (the test's formula) never rises, link 1 stays
    upright, and the error falls to a fraction of its start — from below (link 2 starting
    near hanging) and from above (link 2 spun faster than its homoclinic orbit)."""
    params = PL.params
    sw = EnergySwing(PL, params, EnergySettings(kp_x=0.0, kd_x=0.0))
    sol = _closed_loop(sw, params, np.array(s0, float), 4.0)
    assert sol.success
    e = np.array([_link2(s, params)[0] for s in sol.y.T])
    assert abs(e[0]) > 0.1
    assert np.all(np.diff(e * e) <= 1e-9)
    assert abs(e[-1]) < 0.05 * abs(e[0])
    assert np.abs(sol.y[2] - math.pi / 2).max() < 1e-6 and np.abs(sol.y[3]).max() < 1e-6


#: the success check's starts: the paper's, both links hanging, and link 2 spun past its
#: homoclinic orbit above an upright link 1 (energy to shed, not to pump)
SPUN = (0.0, 0.0, math.pi / 2, 0.0, 0.5, 8.0)


def _runs(duration=10.0):
    starts = np.array([NAMED_STARTS["paper"], NAMED_STARTS["hanging"], SPUN])
    return dipc.simulate_many(starts, duration, plant="dipc", controller="energy", trajectories=1)


@pytest.fixture(scope="module")
def runs():
    return _runs()


@pytest.mark.parametrize("i", [0, 1, 2])
def test_it_balances_in_the_ideal_box(runs, i):
    """No limits, 10 s: balanced at the end (the loop's success test) from each start, caught
    once by the LQR at the first sample whose cost-to-go is at the catch level (computed here
    from the record with the LQR's own P), after pumping — and link 2's energy error (the
    test's formula) at the catch is a small part of its start's."""
    assert runs["success"][i] and runs["stop_reason"][i] == "duration"
    assert runs["catches"][i] == 1
    sw = build_controller(PL, "energy")
    n = int(np.sum(np.isfinite(runs["t"][i])))
    states = runs["states"][i][:n]
    v = np.array([sw.catch.cost_to_go(s) for s in states])
    first = int(np.argmax(v <= sw.enter))
    assert first > 0 and runs["t_switch"][i] == pytest.approx(runs["t"][i][first])
    modes = runs["modes"][i][:n]
    assert set(modes[:first]) == {0} and set(modes[first:]) == {1}   # pump, then balance
    assert sw.mode_names == ("pump", "balance")
    e0, e1 = (abs(_link2(states[k], PL.params)[0]) for k in (0, first))
    assert e1 < 0.1 * e0


def test_benchmark_runs_it_and_the_criteria_agree_with_the_loop():
    from dipc import benchmark as B
    from dipc.boxes import load

    assert "energy" in B.swingup_controllers() and controller_plants("energy") == ("dipc",)
    box = load("ideal")
    names = ["paper", "hanging"]
    rows, keep = B.run_cell("energy", box, names, np.array([NAMED_STARTS[k] for k in names]),
                            10.0, time_steps=False)
    assert [r["start"] for r in rows] == names and "paper" in keep
    assert all(bool(r["success"]) == r["loop_success"] for r in rows)
    assert all(r["success"] and r["swingup_time"] > 0 for r in rows)


def test_settings_round_trip_and_one_line_refusals():
    s = EnergySettings()
    ctrl = build_controller(PL, "energy", {"kp_x": 3.0, "kd_th1": 2.0})
    assert ctrl.swing.gains[2] == 3.0 and ctrl.swing.gains[5] == 2.0
    assert ctrl.swing.gains[0] == s.ke and ctrl.enter == s.catch_level
    for key, value, allowed in (("kp_x", -1.0, "≥ 0"), ("kd_x", -0.5, "≥ 0"),
                                ("a_max", 0.0, "> 0"), ("kp_th1", -1.0, "> 0"),
                                ("lost_level", 0.5, "catch_level"), ("ke", math.inf, "> 0")):
        with pytest.raises(dipc.ConfigError) as e:
            build_controller(PL, "energy", {key: value})
        msg = str(e.value)
        assert "\n" not in msg and key in msg and allowed in msg, msg
    with pytest.raises(dipc.ConfigError, match="did you mean 'controller.kp_x'"):
        build_controller(PL, "energy", {"kpx": 1.0})
    with pytest.raises(dipc.ConfigError, match="'dipc'"):
        build_controller(dipc.plant("pendubot"), "energy")


def test_settings_made_directly_refuse_a_non_number_in_one_line():
    """EnergySettings(...) in Python, not only through a settings table: a string, None or a
    bool for a gain or a level is one ConfigError line naming the field (it was a TypeError
    from math.isfinite, or accepted: a bool)."""
    for key, value in (("ke", "20"), ("kp_x", True), ("catch_level", None), ("lost_level", "x")):
        with pytest.raises(dipc.ConfigError) as e:
            EnergySettings(**{key: value})
        msg = str(e.value)
        assert "\n" not in msg and msg.startswith(key), msg


def test_a_scenario_file_chooses_it_and_checks_its_settings():
    """``[controller] kind = "energy"``: written and read back the same, run from hanging (the
    record says pump, then balance), and a bad value refused on load in one line."""
    from dipc.plant_scenario import PlantScenario
    from dipc.scenario import loads

    sc = loads('initial_state = [0, 0, "-pi/2", 0, 0, 0]\nduration = 8.0\n'
               '[controller]\nkind = "energy"\nkd_x = 2.5')
    assert isinstance(sc, PlantScenario) and loads(sc.to_toml()) == sc
    traj = sc.run()
    assert [e.data["mode"] for e in traj.mode_switches()] == ["pump", "balance"]
    with pytest.raises(dipc.ConfigError) as e:
        loads('[controller]\nkind = "energy"\na_max = -0.5')
    assert "a_max" in str(e.value) and "> 0" in str(e.value) and "\n" not in str(e.value)


def test_python_and_compiled_engines_agree():
    """dipc.simulate with the registry's controller: the compiled loop and the Python loop (the
    controller's Python face, the Switch calling the same kernels) give the same run."""
    s = NAMED_STARTS["hanging"]
    a = dipc.simulate(PL.params, dipc.controller("energy", PL), s, 8.0, engine="compiled")
    b = dipc.simulate(PL.params, dipc.controller("energy", PL), s, 8.0, engine="python")
    np.testing.assert_allclose(a.states, b.states, rtol=0, atol=1e-9)
    assert [e.data["mode"] for e in a.mode_switches()] == ["pump", "balance"]
    assert [(e.time, e.data["mode"]) for e in a.mode_switches()] == \
        [(e.time, e.data["mode"]) for e in b.mode_switches()]


def test_the_gain_search_never_sees_the_benchmarks_starts():
    """benchmarks/energy_gains.py searches on starts of its own: at rest with the cart at 0 and
    θ1, θ2 within the ideal box's ranges, like the benchmark's random starts, but none of the
    benchmark's 18 (nor the paper's or the hanging start); and the defaults are one of its
    grid's combinations (the pick it prints)."""
    import importlib.util
    from pathlib import Path

    from dipc import benchmark as B
    from dipc.boxes import load

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "energy_gains.py"
    spec = importlib.util.spec_from_file_location("energy_gains", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    box = load("ideal")
    mine = mod.search_starts()
    _, theirs, _ = B.start_set(box, B.N_RANDOM, B.SEED)
    assert mine.shape == (mod.N_STARTS, 6) and len(theirs) == 18
    assert np.all(mine[:, [0, 1, 3, 5]] == 0.0)
    assert np.all((box.random_th1[0] <= mine[:, 2]) & (mine[:, 2] <= box.random_th1[1]))
    assert np.all((box.random_th2[0] <= mine[:, 4]) & (mine[:, 4] <= box.random_th2[1]))
    gap = np.abs(mine[:, None, :] - theirs[None, :, :]).max(axis=2)
    assert gap.min() > 1e-3
    s = EnergySettings()
    picks = [mod.settings_of(c) for c in itertools.product(*mod.GRID.values())]
    assert {k: getattr(s, k) for k in picks[0]} in picks
