"""Plants and controllers chosen by name: scenario files, the CLI, recorded runs of any plant.

Truths used: the plant's own equations integrated by a second integrator (SciPy's adaptive
solver) between the recorded samples; a scenario written and read back is the same value; the
discrete closed loop's eigenvalues (from the plant's linearization and the controller's gain)
say whether a run must converge; a batch with per-run settings gives what single runs with
those settings give.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

import dipc
from _cli import run
from dipc.plant_scenario import PlantScenario
from dipc.runs import RunSettings, simulate_many_plant, simulate_plant
from dipc.scenario import loads

NEAR = {"pendubot": (0.05, 0.0, -0.05, 0.0), "triple": (0.02, 0.0, 0.03, 0.0, -0.02, 0.0, 0.02, 0.0),
        "dipc": (0.02, 0.0, 0.03, 0.0, -0.03, 0.0)}


def near_upright(name):
    return np.array(dipc.plant(name).state.target) + np.array(NEAR[name])


@pytest.mark.parametrize("name", ["pendubot", "triple", "dipc"])
def test_a_recorded_run_of_any_plant_follows_its_equations(name):
    """Between two samples the input is held: SciPy's solver from states[i] with inputs[i] on
    the plant's derivative lands on states[i+1] (the loop's RK4 at 1 ms is within 1e-7)."""
    pl = dipc.plant(name)
    traj = simulate_plant(name, "lqr", near_upright(name), 0.5)
    assert traj.states.shape == (501, pl.n_state) and traj.inputs.shape == (501, pl.n_input)
    assert traj.plant == name and traj.state_names == pl.state.names
    for i in (0, 17, 250, 499):
        u = traj.inputs[i]
        sol = scipy.integrate.solve_ivp(lambda _t, s, u=u: pl.derivative(s, u), (0.0, 1e-3),
                                        traj.states[i], rtol=1e-11, atol=1e-12)
        np.testing.assert_allclose(sol.y[:, -1], traj.states[i + 1], atol=1e-7)


@pytest.mark.parametrize("name", ["pendubot", "triple"])
def test_the_lqr_run_converges_as_its_discrete_closed_loop_says(name):
    """The closed loop's eigenvalues (ZOH of the plant's linearization, the controller's K)
    are inside the unit circle, so a start this near the target settles: success."""
    pl = dipc.plant(name)
    ctrl = dipc.controller("lqr", pl, control_rate=1000.0)
    a, b = pl.linearize(pl.state.target, np.zeros(pl.n_input))
    n, m = a.shape[0], b.shape[1]
    big = scipy.linalg.expm(np.block([[a, b], [np.zeros((m, n + m))]]) * 1e-3)
    ad, bd = big[:n, :n], big[:n, n:]
    assert np.max(np.abs(np.linalg.eigvals(ad - bd @ ctrl.K))) < 1.0
    traj = simulate_plant(pl, ctrl, near_upright(name), 10.0)
    assert traj.scenario["metrics"]["success"]
    e = traj.states[-1] - np.array(pl.state.target)
    assert np.all(np.abs(e) <= np.array(pl.state.tol))


@pytest.mark.parametrize("text", [
    '[plant]\nkind = "pendubot"\n[controller]\nq = [10.0, 1.0, 10.0, 1.0]\n[sim]\nu1_max = 6.0',
    'initial_state = [0, 0, "pi/2", 0, 0.1, 0, 0, 0]\n[plant]\nkind = "triple"\nm3 = 0.12\n'
    '[sim]\nrail = 0.5\njoint1_limits = [0.5, 2.5]\nnoise_std = 0.001',
    'duration = 2.0\n[controller]\nkind = "lqr"\nr = [2.0, 3.0]\n[params]\nm2 = 0.12',
    '[plant]\nkind = "pendubot"\n[controller]\nkind = "constant"\nu = [0.5]',
])
def test_a_plant_scenario_written_and_read_back_is_the_same(text):
    sc = loads(text)
    assert isinstance(sc, PlantScenario)
    assert loads(sc.to_toml()) == sc


def test_every_setting_of_a_plant_scenario_is_checked_on_load():
    cases = {
        '[plant]\nkind = "pendubot"\n[controller]\nkind = "albahkali"':
            "controller.kind = 'albahkali': must be used on 'dipc'",
        '[plant]\nkind = "pendubot"\n[sim]\nrail = 0.3': "sim.rail = 0.3: unknown key",
        '[plant]\nkind = "pendubot"\n[controller]\nqq = 1': "did you mean 'controller.q'",
        '[plant]\nkind = "triple"\n[controller]\nr = [1, 0, 1]': "controller.r = [1.0, 0.0, 1.0]: must be 3 finite numbers > 0",
        '[plant]\nkind = "triple"\n[sim]\njoint1_limits = [0, 1]': "initial_state.th1 = -1.5707963267948966: must be within sim.joint1_limits",
        '[plant]\nkind = "pendubot"\n[params]\npreset = "paper"': "params.preset = 'paper': must be a preset of the pendubot",
        '[plant]\nkind = "pendubot"\n[params]\nI2 = -1': "params.I2 = -1.0: must be ≥ −m2·d2²",
        'initial_state = [1, 2]\n[plant]\nkind = "pendubot"': "initial_state = [1, 2]: must be 4 numbers",
    }
    for text, needle in cases.items():
        with pytest.raises(dipc.ConfigError) as info:
            loads(text)
        assert needle in str(info.value), (text, str(info.value))
        assert "\n" not in str(info.value)


def test_the_0_1_scenario_layout_still_gives_the_papers_pair():
    sc = loads('[controller]\nk3 = 500.0\n[sim]\ncontrol_rate = 500.0')
    assert isinstance(sc, dipc.Scenario) and sc.config.k3 == 500.0
    same = loads('[plant]\nkind = "dipc"\n[controller]\nkind = "albahkali"\nk3 = 500.0\n'
                 '[sim]\ncontrol_rate = 500.0')
    assert same == sc


def test_a_batch_with_settings_per_run_gives_what_single_runs_give():
    x0 = np.tile(near_upright("pendubot"), (3, 1))
    q = [[1.0, 1.0, 1.0, 1.0], [30.0, 1.0, 30.0, 1.0], [1.0, 5.0, 1.0, 5.0]]
    r = simulate_many_plant(x0, 2.0, plant="pendubot", controller="lqr", q=q, r=[1.0, 0.5, 2.0],
                            u_max=[np.inf, 3.0, np.inf])
    for i in range(3):
        one = simulate_plant("pendubot", "lqr", x0[i], 2.0,
                             settings=RunSettings(u_max=(np.inf, 3.0, np.inf)[i]),
                             controller_settings_={"q": q[i], "r": [(1.0, 0.5, 2.0)[i]]})
        np.testing.assert_array_equal(r["final_state"][i], one.states[-1])
        assert r["max_abs_u"][i, 0] == pytest.approx(one.scenario["metrics"]["max_abs_u1"], abs=0)
    assert len({tuple(f) for f in r["final_state"]}) == 3   # the settings did change the runs


def test_cli_simulates_any_plant_by_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = run("simulate", "--plant", "pendubot", "--params", "dfki_c1",
                  "--initial-state", "pi/2-0.05,0,0.05,0", "--duration", "3", "--out", "pb")
    assert res.exit_code == 0, res.stderr
    assert "pendubot under lqr" in res.stdout and "balanced at the end" in res.stdout
    m = json.loads((tmp_path / "pb" / "metrics.json").read_text())
    assert m["success"] is True and m["plant"] == "pendubot"
    traj = dipc.Trajectory.load(tmp_path / "pb" / "trajectory.npz")
    assert traj.state_names == ("th1", "th1d", "th2", "th2d") and traj.states.shape[1] == 4
    again = dipc.load_scenario(tmp_path / "pb" / "scenario.toml")
    assert again.preset == "dfki_c1" and again.initial_state[0] == pytest.approx(math.pi / 2 - 0.05)
    header = (tmp_path / "pb" / "trajectory.csv").read_text().splitlines()[0]
    assert header == "t,th1,th1d,th2,th2d,u1,mode"


def test_cli_params_file_sets_the_model(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "p.toml").write_text("m2 = 0.12\nl1 = 0.5\n")
    res = run("simulate", "--params", "p.toml", "--print-scenario")
    assert res.exit_code == 0, res.stderr
    sc = loads(res.stdout)
    assert sc.params.m2 == 0.12 and sc.params.l1 == 0.5 and sc.params.m1 == dipc.PAPER.m1
    (tmp_path / "bad.toml").write_text("mass = 1\n")
    res = run("simulate", "--params", "bad.toml")
    assert res.exit_code == 2 and "--params bad.toml: mass = 1: unknown key" in res.stderr


@pytest.mark.parametrize("args, needle", [
    (["--plant", "pendubo"], "plant.kind = 'pendubo': must be one of acrobot, dipc, double_pendulum, pendubot, triple "
                             "(did you mean 'pendubot'?) (from --plant)"),
    (["--plant", "pendubot", "--controller", "albahkali"], "must be used on 'dipc'"),
    (["--plant", "pendubot", "--k3", "5"], "controller.k3 = 5.0: unknown setting"),
    (["--plant", "pendubot", "--initial-state", "0,0,0"], "must be 4 comma-separated numbers"),
    (["--params", "missing.toml"], "--params = 'missing.toml': must be a preset name or an existing TOML file (or DFKI's"),
    (["--plant", "triple", "--figure", "f.png"], "--figure = 'f.png': must be absent"),
])
def test_cli_refuses_a_bad_choice_in_one_line(tmp_path, monkeypatch, args, needle):
    # the first refusal from a real process (its exit status and stderr), the others in-process
    monkeypatch.chdir(tmp_path)
    if args[1] == "pendubo":
        res = subprocess.run([sys.executable, "-m", "dipc", "simulate", *args], capture_output=True,
                             text=True, timeout=600)
        status, err = res.returncode, res.stderr
    else:
        res = run("simulate", *args)
        status, err = res.exit_code, res.stderr
    assert status == 2, res.stdout + err
    assert needle in err and len(err.strip().splitlines()) == 1, err


# ---- studies of any pair -------------------------------------------------------------------

def test_a_study_of_another_plant_has_that_plants_and_controllers_axes():
    from dipc.studies.spec import parse_study

    spec = parse_study('[study]\nplant = "pendubot"\n[[sweep]]\nname = "w"\n'
                       'q_th2 = {values = [1.0, 10.0]}\nplant_m2 = {relative = [-0.1, 0.1], steps = 3}')
    axes = spec.axes.axes
    assert spec.axes.controller == "lqr" and spec.model == "default"
    assert {"start_th1", "start_th2d", "model_I2", "q_th1", "r_u1", "discrete", "u1_max",
            "noise_th2d"} <= set(axes)
    assert "rail" not in axes and "k3" not in axes and "start_x" not in axes   # no cart, no supervisor
    assert axes["start_th1"].default == pytest.approx(-math.pi / 2)            # the plant's start
    assert axes["model_m2"].default == dipc.plant("pendubot").params.m2


@pytest.mark.parametrize("text, needle", [
    ('[study]\nplant = "pendubo"\n[[sweep]]\nstart_th1 = [0.1]', "study.plant = 'pendubo': must be one of"),
    ('[study]\nplant = "pendubot"\ncontroller = "albahkali"\n[[sweep]]\nstart_th1 = [0.1]',
     "study.controller = 'albahkali': must be used on 'dipc'"),
    ('[study]\nplant = "pendubot"\n[[sweep]]\nk3 = [1.0]', "sweep[0].k3: unknown key"),
    ('[study]\nplant = "pendubot"\nkind = "roa"\n[roa]\nsamples_on = 1\n[[roa.variant]]\nname = "a"',
     "study.kind = 'roa': must be 'sweep' for a study of another plant"),
    ('[study]\nplant = "pendubot"\n[fixed]\nmodel = "paper"\n[[sweep]]\nstart_th1 = [0.1]',
     "fixed.model = 'paper': must be one of 'default', 'dfki_c1', 'dfki_c1_model_1_0'"),
    ('[study]\nplant = "pendubot"\n[fixed]\nnoise_profile = [0.1, 0.1]\n[[sweep]]\nstart_th1 = [0.1]',
     "fixed.noise_profile = [0.1, 0.1]: must be 4 finite numbers"),
    ('[study]\nplant = "pendubot"\nmetrics = ["max_abs_x"]\n[[sweep]]\nstart_th1 = [0.1]',
     "study.metrics[0] = 'max_abs_x': must be one of"),
])
def test_a_study_of_another_plant_refuses_what_that_plant_does_not_have(text, needle):
    from dipc.studies.spec import parse_study

    with pytest.raises(dipc.ConfigError) as info:
        parse_study(text)
    assert needle in str(info.value), str(info.value)


def test_a_bad_axis_value_of_another_pair_is_named_before_the_study_runs(tmp_path):
    from dipc.studies import InlineExecutor, run_study

    study = tmp_path / "s.toml"
    study.write_text('[study]\nplant = "pendubot"\nduration = 0.5\n[[sweep]]\nname = "w"\n'
                     'r_u1 = {values = [1.0, -2.0]}\n')
    with pytest.raises(dipc.ConfigError) as info:
        run_study(study, tmp_path / "out", InlineExecutor(), report=False)
    msg = str(info.value)
    assert msg.startswith("sweep[0] ('w'), run 1: r = [-2.0]: must be 1 finite numbers > 0"), msg
    assert not (tmp_path / "out" / "results.parquet").exists()


def test_a_study_of_the_pendubot_gives_what_single_runs_give(tmp_path):
    """Every row of a study equals simulate_plant with that row's settings."""
    from dipc.studies import InlineExecutor, run_study

    study = tmp_path / "s.toml"
    study.write_text('[study]\nplant = "pendubot"\nduration = 2.0\nmetrics = ["all"]\n'
                     '[fixed]\nstart_th1 = 1.5\nu1_max = 4.0\n[[sweep]]\nname = "w"\n'
                     'q_th2 = {values = [1.0, 20.0]}\nplant_m2 = {relative = [-0.2, 0.2], steps = 2}\n')
    t = run_study(study, tmp_path / "out", InlineExecutor(), report=False).table.to_pydict()
    assert len(t["run"]) == 4
    for i in range(4):
        pl = dipc.plant("pendubot")
        one = simulate_plant(pl, "lqr", (1.5, 0.0, 0.0, 0.0), 2.0,
                             plant_params=pl.params.replace(m2=t["plant_m2"][i]),
                             settings=RunSettings(u_max=4.0),
                             controller_settings_={"q": [1.0, 1.0, t["q_th2"][i], 1.0]})
        np.testing.assert_array_equal([t[f"final_{s}"][i] for s in pl.state.names], one.states[-1])
        assert t["success"][i] == one.scenario["metrics"]["success"]
        assert t["max_abs_u1"][i] == one.scenario["metrics"]["max_abs_u1"]


def test_a_record_of_another_plant_is_drawn_as_series_and_refused_where_only_the_dipc_fits(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    traj = simulate_plant("pendubot", "lqr", near_upright("pendubot"), 0.5)
    traj.save(tmp_path / "trajectory.npz")
    res = run("plot", str(tmp_path), "-o", "s.png")
    assert res.exit_code == 0, res.stderr
    assert (tmp_path / "s.png").read_bytes()[:4] == b"\x89PNG"
    fig = __import__("dipc.plot", fromlist=["plant_series"]).plant_series(traj)
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert "th1 [rad]" in labels and "th2d [rad/s]" in labels and "u1 [N·m]" in labels
    res = run("plot", str(tmp_path), "-o", "f.png", "--kind", "fig5")
    assert res.exit_code == 2 and "--kind = 'fig5'" in res.stderr, res.stderr
    # the animation draws any shipped plant (test_animate.py checks the drawn joints)
    with pytest.raises(dipc.ConfigError, match="another plant's metrics are in"):
        dipc.metrics.summary(traj)
