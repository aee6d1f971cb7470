"""The dfki box and rules (dipc.dfki) against closed forms of known records, and the pendubot's
swing-up under them through the command line (the impulse controller, caught by the LQR)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import dipc
from _cli import one_line_error, run
from _held import held
from dipc import dfki
from dipc.boxes import load as load_box
from dipc.boxes import names as box_names
from dipc.trajectory import Trajectory

PL = dipc.plant("pendubot")
P = PL.preset("dfki_c1")
DT = 0.002


def record(t, states, inputs, stop="duration"):
    return Trajectory(t=np.asarray(t, float), states=np.asarray(states, float),
                      inputs=np.asarray(inputs, float), modes=np.zeros(len(t), dtype=np.int64),
                      mode_names=("open_loop",), scenario={"plant": "pendubot"}, stop_reason=stop)


def test_tip_success_and_swingup_time():
    """Hanging until t = 3 s, then upright (h = l1 + l2 = 0.5 > 0.45): success from 3 s; a last
    sample with link 2 hanging from an upright link 1 (h = 0.2 − 0.3 < 0.45) fails; a run that
    stopped early fails."""
    n = 5001
    t = np.arange(n) * DT
    s = np.zeros((n, 4))
    s[:, 0] = -math.pi / 2
    up = t >= 3.0 - 1e-9
    s[up, 0] = math.pi / 2
    assert dfki.tip_height(s[-1], P) == pytest.approx(0.5, abs=1e-15)
    assert dfki.tip_success(record(t, s, np.zeros((n, 1))), P) == (True, pytest.approx(3.0))
    s2 = s.copy()
    s2[-1, 2] = math.pi
    assert dfki.tip_success(record(t, s2, np.zeros((n, 1))), P)[0] is False
    assert dfki.tip_success(record(t, s, np.zeros((n, 1)), stop="joint1_limit"), P)[0] is False
    # the threshold itself: 0.9·(l1 + l2); link 1 upright, link 2 tilted so that h is just below
    s3 = s.copy()
    s3[up, 2] = math.acos(0.249 / 0.3)      # h = 0.2 + 0.249 = 0.449
    assert dfki.tip_success(record(t, s3, np.zeros((n, 1))), P)[0] is False


def test_criteria_and_score_against_closed_forms():
    """θ1 turning at ω1, θ2 at ω2, a constant τ over T: energy |τ·ω1|·T, input cost τ²·T,
    velocity cost (ω1² + ω2²)·T (the recorded rates), smoothness 0; an input alternating ±a has std(Δτ) ≈ 2a."""
    n, w1, w2, tau = 5001, 0.02, -1.3, 2.5
    t = np.arange(n) * DT
    T = t[-1]
    s = np.zeros((n, 4))
    s[:, 0], s[:, 1] = math.pi / 2 + w1 * t, w1
    s[:, 2], s[:, 3] = -w1 * t, w2       # link 1 within 0.2 rad of upright: h > 0.49 throughout
    c = dfki.evaluate(record(t, s, np.full((n, 1), tau)), P)
    assert c["success"] and c["swingup_time"] == 0.0
    assert c["energy"] == pytest.approx(abs(tau * w1) * T, rel=1e-9)
    assert c["input_cost"] == pytest.approx(tau ** 2 * T, rel=1e-12)
    assert c["velocity_cost"] == pytest.approx((w1 ** 2 + w2 ** 2) * T, rel=1e-12)
    assert c["smoothness"] == pytest.approx(0.0, abs=1e-12)
    want = 1 - (math.tanh(0.0) + math.tanh(math.pi * c["energy"] / 60)
                + math.tanh(math.pi * tau ** 2 * T / 20) + 0.0
                + math.tanh(math.pi * (w1 ** 2 + w2 ** 2) * T / 400)) / 5
    assert c["score"] == pytest.approx(want, rel=1e-12)
    a = 0.3
    alt = np.where(np.arange(n) % 2 == 0, a, -a)[:, None]
    # the n − 1 applied inputs give n − 2 (odd) changes of ±2a: mean 2a/(n − 2)
    std = math.sqrt((2 * a) ** 2 - (2 * a / (n - 2)) ** 2)
    assert dfki.evaluate(record(t, s, alt), P)["smoothness"] == pytest.approx(std, rel=1e-12)
    assert dfki.score({**c, "success": False}) == 0.0


def test_dfki_box_is_the_pendubots():
    b = load_box("dfki")
    assert (b.plant, b.controller, b.rules, b.duration) == ("pendubot", "impulse", "dfki", 10.0)
    assert b.initial_state == pytest.approx((-math.pi / 2, 0.0, 0.0, 0.0))
    rs = b.sim_config()
    assert (rs.control_rate, rs.substeps, rs.u_max) == (500.0, 1, (6.0,))
    assert "dfki" not in box_names("dipc") and "dfki" in box_names("pendubot")
    res = run("simulate", "--box", "dfki", "--plant", "dipc", "--print-scenario")
    one_line_error(res, "dfki", "pendubot")


def test_pendubot_swings_up_under_dfki_rules_from_the_cli(tmp_path):
    """dipc simulate --plant pendubot --params dfki_c1 --box dfki: the impulse controller swings
    the pendubot up from hanging within the rules (|τ1| ≤ 6 N·m, 500 Hz, 10 s) and the LQR
    holds it: their success (tip above 0.45 m to the end) and ours (final state upright)."""
    out = tmp_path / "run"
    res = run("simulate", "--plant", "pendubot", "--params", "dfki_c1", "--box", "dfki",
              "--out", out)
    assert res.exit_code == 0, res.output
    m = json.loads((out / "metrics.json").read_text())
    assert m["plant"] == "pendubot" and m["controller"] == "impulse"
    assert m["success"] is True and m["dfki"]["success"] is True
    assert 0 < m["dfki"]["swingup_time"] < 10 and 0 < m["dfki"]["score"] < 1
    traj = Trajectory.load(out / "trajectory.npz")
    assert traj.plant == "pendubot" and traj.state_names == ("th1", "th1d", "th2", "th2d")
    assert np.max(np.abs(traj.inputs)) <= 6.0 + 1e-12
    np.testing.assert_allclose(np.diff(traj.t), DT, atol=1e-12)
    assert traj.states[0] == pytest.approx([-math.pi / 2, 0, 0, 0])
    # the record's own tip height says the same as the metrics
    assert dfki.tip_height(traj.states[-1], P) > 0.45
    used = {traj.mode_names[c] for c in np.unique(traj.modes)}
    # the box's maneuvers are shaped (profile "quintic"): each ends at rest with no brake
    assert used >= {"approach", "hold", "balance"} and used & {"drive_ccw", "drive_cw"}


def test_a_plant_boxs_keys_are_checked(tmp_path):
    """A box of another plant: its [settings] are its controller's (checked like a scenario's),
    its [sim] keys and start are the plant's, and it has no [benchmark]."""
    from dipc.errors import ConfigError

    base = 'plant = "pendubot"\ncontroller = "impulse"\n'
    cases = {"[settings]\nk9 = 1.0\n": "settings.k9",
             "[settings]\nalpha = 3.0\n": "settings.alpha",
             "[sim]\nu2_max = 1.0\n": "u2_max",
             'initial_state = [0.0, 0.0]\n': "initial_state",
             "[benchmark]\nstarts = ['paper']\n": "benchmark"}
    for i, (text, field) in enumerate(cases.items()):
        path = tmp_path / f"b{i}.toml"
        path.write_text(base + text)
        with pytest.raises(ConfigError) as err:
            load_box(path)
        msg = str(err.value)
        assert "\n" not in msg and field in msg, msg
    ok = tmp_path / "ok.toml"
    ok.write_text(base + "[settings]\nalpha = 0.3\n")
    assert load_box(ok).settings == {"alpha": 0.3}


def test_a_boxs_controller_and_settings_are_checked_alike_on_every_plant(tmp_path):
    """One rule for the DIPC's boxes and the other plants': the controller must serve the plant
    (the registry's pairs) and its [settings] are its settings class's, so a pair the registry
    refuses or a setting the controller does not have is refused when the box loads."""
    from dipc.errors import ConfigError

    cases = {'plant = "pendubot"\ncontroller = "energy"\n': "controller",  # energy: the DIPC's
             'controller = "fantoni"\n': "controller",                    # fantoni: the pendubot's
             'controller = "impulse"\n[settings]\nk9 = 1.0\n': "settings.k9"}
    for i, (text, field) in enumerate(cases.items()):
        path = tmp_path / f"b{i}.toml"
        path.write_text(text)
        with pytest.raises(ConfigError) as err:
            load_box(path)
        msg = str(err.value)
        assert "\n" not in msg and field in msg, msg


# ------------------------------------------------------------------ robustness v2: the six sweeps

def test_perturbation_profiles_follow_dfkis_draw():
    """Each profile: 3 pulses per joint, centres in order at least 1 s apart after 1 s and before
    the end (their min_t_dist), widths in [0.05, 0.1] s, |amplitudes| in [0.5, 5] N·m of either
    sign; the same seed gives the same profiles, another seed others."""
    draws = [dfki.perturbation_draw(np.random.default_rng(s)) for s in range(40)]
    for mu, sig, amp in draws:
        assert mu.shape == sig.shape == amp.shape == (2, 3)
        c = np.sort(mu.ravel())
        assert c[0] >= 1.0 and c[-1] <= 10.0 - 1.0 and np.all(np.diff(c) >= 1.0)
        assert np.all((sig >= 0.05) & (sig <= 0.1))
        assert np.all((np.abs(amp) >= 0.5) & (np.abs(amp) <= 5.0))
    signs = np.sign(np.concatenate([a.ravel() for _, _, a in draws]))
    assert 0.3 < np.mean(signs > 0) < 0.7
    a, b = dfki.sweep_runs("perturbations", P, seed=0), dfki.sweep_runs("perturbations", P, seed=0)
    assert len(a[0]) == len(a[1]["disturbance"]) == 50
    assert all(np.array_equal(x[0], y[0]) for x, y in zip(a[0], b[0], strict=True))
    np.testing.assert_array_equal(a[1]["disturbance"][7], b[1]["disturbance"][7])
    r0, r1 = (dfki.perturbation_draw(np.random.default_rng(s))[0] for s in (0, 1))
    assert not np.array_equal(r0, r1)
    with pytest.raises(ValueError, match="per_joint"):
        dfki.perturbation_draw(np.random.default_rng(0), per_joint=5)


def _pendubot_rhs(p, tau_of_t):
    """The pendubot with torques τ(t) on both joints and no motor torque (M(q)·q̈ + h = τ)."""
    from dipc.plants.generated import pendubot as kern

    def f(t, s):
        up, h = kern.mass_bias(p, tuple(s))
        M = np.array([[up[0], up[1]], [up[1], up[2]]])
        qdd = np.linalg.solve(M, tau_of_t(t) - np.array(h))
        return [s[1], qdd[0], s[3], qdd[1]]
    return f


def test_a_perturbation_profile_is_dfkis_torque_array_as_their_simulator_indexes_it():
    """Row k is what dfki's simulator adds over step k: their array A·exp(−(t − μ)²/2σ²) summed
    per joint at t = j·dt, read at int(t/dt) with their clock t summed step by step (written
    out here as their loop does it, in Python floats)."""
    mu = np.array([[1.3, 4.1, 7.7], [2.5, 5.9, 8.8]])
    sig = np.array([[0.05, 0.07, 0.1], [0.06, 0.08, 0.09]])
    amp = np.array([[2.0, -4.5, 0.7], [-1.0, 3.0, 5.0]])
    d = dfki.perturbation_disturbance(mu, sig, amp, duration=10.0, dt=DT)
    assert d.shape == (5000, 2)
    t, want = 0.0, []
    for _ in range(5000):
        j = int(t / DT)
        want.append([sum(a * math.exp(-((j * DT - m) ** 2) / (2 * s_ ** 2))
                         for m, s_, a in zip(mu[q], sig[q], amp[q], strict=True)) for q in (0, 1)])
        t += DT
    np.testing.assert_allclose(d, want, rtol=1e-12, atol=1e-300)


def test_a_perturbation_in_the_loop_is_the_pendubot_driven_by_the_torque():
    """A profile's joint-1 pulse (joint 2's dropped by the plant's actuation) in the compiled
    loop, no motor torque, from hanging at rest: the pendubot driven by the pulse torque on
    joint 1 (SciPy, the continuous pulse) to 1 % of the motion, the chain bent or not."""
    import scipy.integrate

    from dipc.runs import simulate_many_plant

    p = tuple(float(v) for v in P.as_array())
    mu = np.array([[0.42], [0.45]])
    sig = np.array([[0.05], [0.08]])
    amp = np.array([[4.0], [-3.0]])
    n = round(0.9 / DT)
    r = simulate_many_plant(np.array([PL.start]), n * DT, plant="pendubot", controller=held(PL, (0.0,)),
                            params=P, control_rate=500.0, substeps=1, u_max=[6.0],
                            disturbance=dfki.perturbation_disturbance(mu, sig, amp, n * DT, DT))
    sol = scipy.integrate.solve_ivp(
        _pendubot_rhs(p, lambda t: dfki.perturbation_torque([t], mu, sig, amp)[0] * [1.0, 0.0]),
        (0.0, n * DT), list(PL.start), method="DOP853", rtol=1e-10, atol=1e-12, max_step=0.005)
    ref = sol.y[:, -1]
    assert np.max(np.abs(ref[[1, 3]])) > 1.0 and np.max(np.abs(sol.y[2])) > 0.3   # moved, bent
    np.testing.assert_allclose(r["final_state"][0], ref, atol=0.01 * np.max(np.abs(ref)))


def test_a_profiles_kicks_in_the_loop_are_jumps_of_the_state():
    """Pushes of a profile on the compiled pendubot batch (the LQR, which keeps no memory, near
    upright): the run equals the run without them up to the first kick, and the run from the
    kicked state after it (the state jumps at the kick's sample, the controller sees it there)."""
    from dipc.runs import RunSettings, simulate_many_plant, simulate_plant

    x0 = np.array([math.pi / 2 - 0.05, 0.0, 0.08, 0.0])
    kick = (0.5, (0.0, 0.4, 0.0, -0.9))
    kw = dict(plant="pendubot", controller="lqr", params=P, control_rate=500.0, substeps=1)
    b = simulate_many_plant(np.array([x0, x0]), 1.0, trajectories=1, pushes=[[kick], []], **kw)
    rs = RunSettings(control_rate=500.0, substeps=1)
    a = simulate_plant("pendubot", "lqr", x0, 0.5, params=P, settings=rs)
    c = simulate_plant("pendubot", "lqr", a.states[-1] + np.array(kick[1]), 0.5, params=P,
                       settings=rs)
    k = round(0.5 / DT)
    kicked, free = np.asarray(b["states"][0]), np.asarray(b["states"][1])
    np.testing.assert_allclose(kicked[:k], a.states[:k], atol=1e-12)
    np.testing.assert_allclose(kicked[k:k + len(c.t)], c.states, atol=1e-9)
    assert np.max(np.abs(kicked[k] - free[k])) > 0.3


def test_torque_noise_and_response_sweeps_carry_their_rig_into_each_run():
    """Two grid points of each actuator sweep: the sweep's rigs hold its values, each run of a
    two-run batch equals that run alone (its own rig, not its neighbour's), the response changes
    the run, and the noise repeats from its seed. The generic LQR drives the runs: the rig is
    the controller's surroundings, and that loop compiles in a fraction of the impulse
    controller's time (rig and single runs: tests/test_rig.py)."""
    from dipc.runs import simulate_many_plant

    kw = dict(plant="pendubot", controller="lqr", params=P, control_rate=500.0, substeps=1,
              u_max=[6.0], seed=3)
    for sweep in ("torque_response", "torque_noise"):
        values, extra = dfki.sweep_runs(sweep, P, seed=3)
        pick = [5, 20]
        rigs = [extra["rig"][i * dfki.SWEEPS[sweep].runs] for i in pick]
        assert [r.actuator_response[0] if sweep == "torque_response" else r.input_noise_std[0]
                for r in rigs] == pytest.approx([values[i] for i in pick])
        both = np.asarray(simulate_many_plant(np.tile(PL.start, (2, 1)), 1.5, rig=rigs,
                                              **kw)["final_state"])
        assert not np.array_equal(both[0], both[1])    # k = 0.575 against 2, σ 0.275 against 1.1
        if sweep == "torque_response":   # a noise-free run: alone it is the same run
            for j, rig in enumerate(rigs):
                alone = simulate_many_plant(np.array([PL.start]), 1.5, rig=[rig], **kw)
                np.testing.assert_array_equal(np.asarray(alone["final_state"])[0], both[j])
        else:   # σ > 0 changes the run; the same seed repeats it
            again = simulate_many_plant(np.tile(PL.start, (2, 1)), 1.5, rig=rigs, **kw)
            np.testing.assert_array_equal(np.asarray(again["final_state"]), both)


def test_robustness_runs_all_six_sweeps():
    """RUNNABLE is every sweep of v2; a subset runs only its sweeps, names the rest missing and
    scores their mean; an unknown sweep is refused naming the known ones."""
    assert dfki.RUNNABLE == tuple(dfki.SWEEPS) and len(dfki.SWEEPS) == 6
    # velocity noise: a sweep the loop runs without the rig's code path (cheap to compile)
    r = dfki.robustness(params=P, duration=0.5, sweeps=["velocity_noise"], **load_box("dfki").settings)
    assert r["missing"] == [k for k in dfki.SWEEPS if k != "velocity_noise"]
    assert len(r["successes"]["velocity_noise"]) == dfki.GRID
    assert len(r["runs"]["velocity_noise"]) == 10 * dfki.GRID
    assert r["score"] == r["velocity_noise"] == 0.0     # nobody is upright after 0.5 s
    with pytest.raises(ValueError, match="torque_noise"):
        dfki.robustness(params=P, sweeps=["pushes"])


# ------------------------------------------------- robustness v2: the definitions, from dfki's code
# Written from dfki-ric-underactuated-lab/double_pendulum (read at 1e8544e6):
# leaderboard/pendubot/robustness_v2/benchmark_controller.py, benchmark_controller(): N_var = 21,
#   eps = [0.35, 0.35, 1.0, 1.0] on the final state only; mpar_vars = [Ir, m1r1, I1, b1, cf1,
#   m2r2, m2, I2, b2, cf2]; Ir: linspace(0, 1e-4); m·r, I, m2: get_par_list(nominal, 0.75, 1.25);
#   b: linspace(−0.1, 0.1); cf: linspace(−0.2, 0.2); meas noise "vel" linspace(0, 0.5); u noise
#   linspace(0, 1.1); u_responses linspace(0.1, 2.0); delay "posvel" linspace(0, 0.04);
#   perturbation_repetitions = 50; the call leaves benchmark()'s repetitions at its default 10.
# src/python/double_pendulum/analysis/benchmark_scores.py: get_measurement_noise_score and
#   get_unoise_score: a sigma passes when np.average(its successes) > 0.5, score S/N over the
#   sigmas; the others S/N over their runs; create_leaderboard.py: the mean of the six (1/6 each).
# simulation/simulation.py, Simulator.get_measurement: the state int(delay/dt) steps back.
DFKI_GRIDS = {"velocity_noise": (0.0, 0.5), "torque_noise": (0.0, 1.1),
              "torque_response": (0.1, 2.0), "delay": (0.0, 0.04)}
DFKI_MODEL = {"Ir": (0.0, 1e-4), "m1r1": "rel", "I1": "rel", "b1": (-0.1, 0.1),
              "cf1": (-0.2, 0.2), "m2r2": "rel", "m2": "rel", "I2": "rel", "b2": (-0.1, 0.1),
              "cf2": (-0.2, 0.2)}


def test_the_sweeps_grids_and_run_counts_are_dfkis():
    """Each sweep's grid, runs per value (the noise sweeps: 10, adjacent; the others one),
    the delay in samples, 50 perturbation profiles, and the seed: the same seed the same runs."""
    assert tuple(dfki.SWEEPS) == ("model_parameters", "velocity_noise", "torque_noise",
                                  "torque_response", "delay", "perturbations")
    assert dfki.GRID == 21 and dfki.ROBUST_TOL == (0.35, 1.0)
    for name, (lo, hi) in DFKI_GRIDS.items():
        values, extra = dfki.sweep_runs(name, P, seed=4)
        np.testing.assert_array_equal(values, np.linspace(lo, hi, 21))
        each = np.repeat(values, 10 if "noise" in name else 1)
        if name == "velocity_noise":
            std = np.asarray(extra["noise_std"])
            np.testing.assert_array_equal(std[:, [1, 3]], np.column_stack([each, each]))
            assert not std[:, [0, 2]].any() and extra["seed"] == 4
        elif name == "torque_noise":
            assert [r.input_noise_std for r in extra["rig"]] == [(v,) for v in each]
            assert extra["seed"] == 4
        elif name == "torque_response":
            assert [r.actuator_response for r in extra["rig"]] == [(v,) for v in each]
        else:
            assert extra["delay"] == list(range(21))      # 0 … 40 ms at 2 ms
    draws, extra = dfki.sweep_runs("perturbations", P, seed=4)
    assert len(draws) == len(extra["disturbance"]) == 50
    again, _ = dfki.sweep_runs("perturbations", P, seed=4)
    other, _ = dfki.sweep_runs("perturbations", P, seed=5)
    assert np.array_equal(draws[9][0], again[9][0]) and not np.array_equal(draws[9][0], other[9][0])


def _dfki_dynamics(d, q, qd):
    """dfki's pendubot (DoublePendulumPlant, "UnderactuatedLecture"): M with the rotor (one Ir
    at gear ratio gr: gr²·Ir + Ir, −gr·Ir, gr²·Ir), h = C·q̇ − G + F with their Coriolis matrix,
    gravity and friction F = b·q̇ + cf·atan(100·q̇); d in their names (I about the joints)."""
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    k = d["m2"] * P.l1 * d["r2"]
    ir, gr = d["Ir"], d["gr"]
    M = [d["I1"] + d["I2"] + d["m2"] * P.l1 ** 2 + 2 * k * c2 + gr ** 2 * ir + ir,
         d["I2"] + k * c2 - gr * ir, d["I2"] + gr ** 2 * ir]
    C = np.array([[-2 * k * s2 * qd[1], -k * s2 * qd[1]], [k * s2 * qd[0], 0.0]])
    G = np.array([-d["m1"] * P.g * d["r1"] * math.sin(q[0])
                  - d["m2"] * P.g * (P.l1 * math.sin(q[0]) + d["r2"] * math.sin(q[0] + q[1])),
                  -d["m2"] * P.g * d["r2"] * math.sin(q[0] + q[1])])
    F = np.array([d["b1"] * qd[0] + d["cf1"] * math.atan(100 * qd[0]),
                  d["b2"] * qd[1] + d["cf2"] * math.atan(100 * qd[1])])
    return M, C @ qd - G + F


def test_the_model_sweep_is_dfkis_parameters_on_dfkis_plant():
    """Their ten parameters in their order and grids; those dipc's plant has no fields for
    (today motor inertia, damping, Coulomb friction) listed as missing and refused; each run's
    plant is dfki's plant with that parameter changed: their mass matrix and bias (inertias
    about the joints, m·r changing r, m2 keeping r2 and I2 about the joint; rotor at gear ratio
    6, friction) against dipc's kernel at random states; a value skipped is one whose inertia
    about the centre of mass, I_joint − m·r², is negative, or a negative friction."""
    from dipc.plants.generated import pendubot as kern

    assert tuple(dfki.MODEL_GRID) == tuple(DFKI_MODEL)
    five = {"Ir", "b1", "cf1", "b2", "cf2"}
    assert set(dfki.model_missing(P)) == (five if "b1" not in PL.param_fields else set())
    m1, m2, r1, r2 = P.m1, P.m2, P.d1, P.d2
    nominal = {"m1r1": m1 * r1, "I1": P.I1 + m1 * r1 ** 2, "m2r2": m2 * r2, "m2": m2,
               "I2": P.I2 + m2 * r2 ** 2, "Ir": 0.0, "b1": 0.0, "cf1": 0.0, "b2": 0.0, "cf2": 0.0}
    for name, grid in DFKI_MODEL.items():
        want = np.linspace(0.75, 1.25, 21) * nominal[name] if grid == "rel" else np.linspace(*grid, 21)
        np.testing.assert_allclose(dfki.model_values(name, P), want, rtol=1e-15)
    for name in dfki.model_missing(P):
        with pytest.raises(ValueError, match=name):
            dfki.model_plant(P, name, 0.1)
    values, runs, skipped = dfki.model_sweep(P)
    assert len(values) + len(skipped) == 21 * (10 - len(dfki.model_missing(P)))
    assert len(runs["plant_m1"]) == len(values)
    rng = np.random.default_rng(1)

    def theirs(name, v):
        d = {**nominal, name: v, "m1": m1, "gr": 6.0}
        d["r1"] = d["m1r1"] / m1
        d["r2"] = d["m2r2"] / m2 if name != "m2" else r2
        return d
    for i, (name, v) in enumerate(values):
        d = theirs(name, v)
        row = P.replace(**{f: runs[f"plant_{f}"][i] for f in P.as_dict()})
        q, qd = rng.uniform(-math.pi, math.pi, 2), rng.uniform(-3, 3, 2)   # their q1 from hanging
        up, h = kern.mass_bias(tuple(row.as_array()), (q[0] - math.pi / 2, qd[0], q[1], qd[1]))
        M, bias = _dfki_dynamics(d, q, qd)
        np.testing.assert_allclose(up, M, rtol=1e-12)
        np.testing.assert_allclose(h, bias, rtol=1e-10, atol=1e-12)
    for name, v in skipped:
        d = theirs(name, v)
        assert min(d["I1"] - m1 * d["r1"] ** 2, d["I2"] - d["m2"] * d["r2"] ** 2) < 0 or (
            name[0] in "bc" and v < 0)


def test_sub_scores_success_and_score_follow_dfkis_rules():
    """A noise value passes when more than half of its 10 runs do (5 of 10 fails, 6 passes); the
    other sweeps count each run; the success test is strict (0.35 rad off fails, as their <)."""
    ten = lambda k: [True] * k + [False] * (10 - k)   # noqa: E731
    ok = ten(5) + ten(6) + ten(10) + [False] * 180
    passed, frac = dfki.sub_score("velocity_noise", ok)
    assert list(passed[:3]) == [False, True, True] and frac == pytest.approx(2 / 21)
    assert dfki.sub_score("torque_noise", ok)[1] == frac
    runs = [True] * 30 + [False] * 20
    assert dfki.sub_score("perturbations", runs)[1] == pytest.approx(30 / 50)
    assert dfki.sub_score("delay", runs[:21])[1] == 1.0
    up = np.array([math.pi / 2, 0.0, 0.0, 0.0])
    assert dfki._final_ok(up)[0] and dfki._final_ok(up + [2 * math.pi, 0.99, -0.34, -0.99])[0]
    for off in ([0.35, 0, 0, 0], [0, 0, 0.35, 0], [0, 1.0, 0, 0], [0, 0, 0, -1.0]):
        assert not dfki._final_ok(up + off)[0]
