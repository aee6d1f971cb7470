"""DFKI's real robots in dipc: their model files load exactly, and dipc's two-link arm is their
published forward dynamics.

The truth here is DFKI's model as documented in their repository (``double_pendulum/model/
plant.py``, formulas "UnderactuatedLecture"), written afresh in this file in their own
coordinates (q1 = 0 hanging, inertias about the joints, ``r`` the centre-of-mass distances):

    M(q) q̈ + C(q, q̇) q̇ = G(q) + B τ − F(q̇)

with, for a = m2·l1·r2,
    M = [[I1 + I2 + m2·l1² + 2a·cos q2 + gr²·Ir + Ir,  I2 + a·cos q2 − gr·Ir],
         [I2 + a·cos q2 − gr·Ir,                          I2 + gr²·Ir]],
    C·q̇ = (−a·sin q2·(2·q̇1·q̇2 + q̇2²),  a·sin q2·q̇1²),
    G = (−g·(m1·r1 + m2·l1)·sin q1 − m2·g·r2·sin(q1 + q2),  −m2·g·r2·sin(q1 + q2)),
    F = b·q̇ + cf·atan(100·q̇),
and compared with dipc's derivative after the mapping θ1 = q1 − π/2, θ2 = q2.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import dipc
from dipc.data import DFKI
from dipc.dfki_files import MODEL_KEYS, read_flat_yaml, read_model
from dipc.errors import ConfigError
from dipc.plants.chain import load_presets

MODELS = {"dfki_c1_model_1_0": "c1_model_1.0.yml", "dfki_c1_model_2_0": "c1_model_2.0.yml",
          "dfki_a0_model_2_0": "a0_model_2.0.yml", "dfki_a0_model_2_1": "a0_model_2.1.yml"}
#: each variant's B (their torque-limit rule: tl1 = 0 → joint 1 passive, tl2 = 0 → joint 2)
B = {"double_pendulum": np.eye(2), "pendubot": np.array([[1.0], [0.0]]),
     "acrobot": np.array([[0.0], [1.0]])}


def _dfki_qdd(k: dict, q, qd, tau):
    """DFKI's forward dynamics (module docstring), in their coordinates, from their file's
    numbers ``k`` (a dict of the yml's keys); tau the two joint torques."""
    q1, q2 = q
    a = k["m2"] * k["l1"] * k["r2"]
    rot = k["Ir"]
    M = np.array([[k["I1"] + k["I2"] + k["m2"] * k["l1"] ** 2 + 2 * a * math.cos(q2)
                   + k["gr"] ** 2 * rot + rot, k["I2"] + a * math.cos(q2) - k["gr"] * rot],
                  [k["I2"] + a * math.cos(q2) - k["gr"] * rot, k["I2"] + k["gr"] ** 2 * rot]])
    coriolis = np.array([-a * math.sin(q2) * (2 * qd[0] * qd[1] + qd[1] ** 2),
                         a * math.sin(q2) * qd[0] ** 2])
    s12 = math.sin(q1 + q2)
    gravity = np.array([-k["g"] * (k["m1"] * k["r1"] + k["m2"] * k["l1"]) * math.sin(q1)
                        - k["m2"] * k["g"] * k["r2"] * s12, -k["m2"] * k["g"] * k["r2"] * s12])
    fric = np.array([k[f"b{i}"] * qd[i - 1] + k[f"cf{i}"] * math.atan(100.0 * qd[i - 1])
                     for i in (1, 2)])
    (m11, m12), (m21, m22) = M
    r1, r2 = gravity + np.asarray(tau) - coriolis - fric
    det = m11 * m22 - m12 * m21   # M q̈ = r, the 2×2 system solved by Cramer's rule
    return np.array([(m22 * r1 - m12 * r2) / det, (m11 * r2 - m21 * r1) / det])


def test_presets_are_dfkis_files_to_the_last_bit():
    presets = load_presets("double_pendulum")
    for preset, file in MODELS.items():
        assert presets[preset] == read_model(DFKI / file).params, preset
    rigid = {k: v for k, v in presets["dfki_c1_model_1_0"].items()
             if not k.startswith(("Ir", "gr", "b", "cf"))}
    assert {k: presets["dfki_c1"][k] for k in rigid} == rigid
    assert all(presets["dfki_c1"][k] == 0.0 for k in presets["dfki_c1"] if k not in rigid and k != "kf")
    # the file's own numbers, as printed there
    raw = read_flat_yaml(DFKI / "c1_model_1.0.yml")
    assert (raw["I2"], raw["m2"], raw["r2"], raw["Ir"]) == (
        0.05086984812807257, 0.6255677234174437, 0.25569305436052964, 6.287203962819607e-05)
    assert read_model(DFKI / "a0_model_2.1.yml").variant == "pendubot"
    assert read_model(DFKI / "c1_model_1.0.yml").variant == "double_pendulum"


@pytest.mark.parametrize("file", sorted(MODELS.values()))
@pytest.mark.parametrize("variant", sorted(B))
def test_derivative_is_dfkis_forward_dynamics(file, variant, rng):
    """dipc's derivative with a DFKI model file equals their equations to 1e-12, at random
    states (fast ones too, where the atan friction saturates, and slow ones on its slope)."""
    raw = read_flat_yaml(DFKI / file)
    pl = dipc.plant(variant)
    params = pl.make_params(**read_model(DFKI / file).params)
    for k in range(40):
        q = rng.uniform(-math.pi, math.pi, 2)
        qd = rng.uniform(-8, 8, 2) if k % 2 else rng.uniform(-0.02, 0.02, 2)
        u = rng.uniform(-6, 6, B[variant].shape[1])
        want = _dfki_qdd(raw, q, qd, B[variant] @ u)
        s = (q[0] - math.pi / 2, qd[0], q[1], qd[1])
        got = pl.derivative(s, u, params)
        np.testing.assert_allclose(got[[0, 2]], qd, rtol=0, atol=0)
        np.testing.assert_allclose(got[[1, 3]], want, rtol=1e-12, atol=1e-12)


def test_params_yml_from_the_cli_and_its_errors(tmp_path):
    from dipc.plant_scenario import load_params_file

    table = load_params_file(DFKI / "a0_model_2.1.yml", dipc.plant("pendubot"))
    assert table == read_model(DFKI / "a0_model_2.1.yml").params
    with pytest.raises(ConfigError, match="is for the two-link arm"):
        load_params_file(DFKI / "a0_model_2.1.yml", dipc.plant("triple"))
    good = (DFKI / "c1_model_1.0.yml").read_text()
    cases = {"mass: 1.0\n": "line 18: 'mass: 1.0': must be 'key: number'",
             "m1: 1.0\n": "line 18: m1 given twice",
             "": None}
    for extra, msg in cases.items():
        path = tmp_path / "m.yml"
        path.write_text(good + extra)
        if msg is None:
            assert read_flat_yaml(path) == read_flat_yaml(DFKI / "c1_model_1.0.yml")
            continue
        with pytest.raises(ConfigError) as err:
            read_flat_yaml(path)
        assert msg in str(err.value) and "\n" not in str(err.value)
    path.write_text(good.replace("g: 9.81", "g: heavy"))
    with pytest.raises(ConfigError, match="g = 'heavy': must be a finite number"):
        read_flat_yaml(path)
    path.write_text(good.replace("tl2: 10.0\n", "# no tl2\n"))
    with pytest.raises(ConfigError, match="tl2 missing"):
        read_flat_yaml(path)
    assert set(MODEL_KEYS) == set(read_flat_yaml(DFKI / "a0_model_2.0.yml"))


# ---- logs in, replay -----------------------------------------------------------------------------

C1_LOG = DFKI / "c1_20230629-154220-swingup.csv.gz"
A0_LOG = DFKI / "a0_20220819-174435-pendubot-swingup.csv.gz"


def test_dfki_log_reads_in_dipcs_coordinates_with_its_late_periods():
    import csv
    import gzip
    import io

    from dipc.logs import read_dfki, read_log

    log = read_log(C1_LOG, dipc.plant("double_pendulum"))
    with io.TextIOWrapper(gzip.open(C1_LOG), encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert len(log) == len(rows) == 2996
    k = 1234
    row = {c: float(v) for c, v in rows[k].items()}
    assert tuple(log.states[k]) == (row["pos_meas1"] - math.pi / 2, row["vel_meas1"],
                                    row["pos_meas2"], row["vel_meas2"])
    assert tuple(log.inputs[k]) == (row["tau_con1"], row["tau_con2"])
    assert log.extra["tau_meas1"][k] == row["tau_meas1"]
    # the 2 ms loop's late periods are kept as they are, not refused
    assert np.median(log.steps) == pytest.approx(0.002, abs=1e-6) and log.steps.max() > 0.0035
    meas = read_dfki(C1_LOG, torque="measured")
    assert meas.inputs[k, 1] == row["tau_meas2"]
    pend = read_log(A0_LOG, dipc.plant("pendubot"))
    assert pend.inputs.shape == (len(pend), 1) and pend.plant == "pendubot"
    with pytest.raises(ConfigError, match="^plant = 'triple'"):
        read_log(A0_LOG, dipc.plant("triple"))


def _second_integrator_log(tmp_path, rng, rates=True, smooth=False):
    """A log of the C.1 model with rotors and friction under random held torques at jittered,
    sometimes late, time stamps, integrated by scipy's DOP853 from DFKI's equations above."""
    from scipy.integrate import solve_ivp

    raw = read_flat_yaml(DFKI / "c1_model_1.0.yml")
    steps = 0.002 + rng.uniform(-5e-5, 5e-5, 600)
    steps[rng.choice(600, 8, replace=False)] = 0.0036
    t = np.concatenate([[0.0], np.cumsum(steps)])
    u = rng.uniform(-1.5, 1.5, (len(t), 2)) if not smooth else \
        np.column_stack([1.5 * np.sin(2 * np.pi * t), np.cos(3 * t)])
    x = np.array([0.3, 0.0, -0.2, 0.0])   # DFKI's (q1, q2, q̇1, q̇2)
    out = [x]
    for i in range(len(t) - 1):
        sol = solve_ivp(lambda _t, y, i=i: np.concatenate((y[2:], _dfki_qdd(raw, y[:2], y[2:],
                                                                            u[i]))),
                        (t[i], t[i + 1]), out[-1], method="DOP853", rtol=1e-12, atol=1e-12)
        out.append(sol.y[:, -1])
    q = np.array(out)
    cols = {"t": t, "th1": q[:, 0] - math.pi / 2, "th2": q[:, 1], "u1": u[:, 0], "u2": u[:, 1]}
    if rates:
        cols |= {"th1d": q[:, 2], "th2d": q[:, 3]}
    path = tmp_path / "log.csv"
    path.write_text(",".join(cols) + ",mode\n" + "".join(
        ",".join(repr(float(cols[c][i])) for c in cols) + ",open_loop\n" for i in range(len(t))))
    return path, q


def test_replay_of_a_second_integrators_log_is_exact(tmp_path, rng):
    """The log's own inputs, held over its jittered and late intervals, reproduce a run
    integrated independently (DFKI's equations, DOP853): the hold and the time stamps are
    read as they are."""
    from dipc.logs import read_log
    from dipc.replay import replay

    pl = dipc.plant("double_pendulum")
    path, q = _second_integrator_log(tmp_path, rng)
    log, params = read_log(path, pl), pl.preset("dfki_c1_model_1_0")
    rep = replay(log, pl, params)
    assert rep.within == pytest.approx(rep.t[-1] - rep.t[0])
    assert np.abs(rep.error[:, list(rep.angles)]).max() < 2e-5    # the default step, 0.25 ms
    assert np.abs(replay(log, pl, params, max_step=2e-5).error).max() < 1e-7
    # and with the rotors and friction left out, the same log is not reproduced
    assert np.abs(replay(read_log(path, pl), pl, pl.preset("dfki_c1")).error).max() > 1e-3


def test_a_log_without_rates_and_bad_logs(tmp_path, rng):
    from dipc.logs import read_log

    pl = dipc.plant("double_pendulum")
    path, q = _second_integrator_log(tmp_path, rng, rates=False, smooth=True)
    log = read_log(path, pl)
    # rates by central differences of the positions: O(dt²) of the true rates, but for the
    # kinks the atan friction puts where a rate crosses zero
    err = log.states[1:-1, [1, 3]] - q[1:-1, 2:]
    assert np.sqrt(np.mean(err ** 2)) < 1e-3 and np.abs(err).max() < 1e-2
    text = path.read_text().splitlines()
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(text[:3] + [text[2]] + text[4:]) + "\n")
    with pytest.raises(ConfigError, match=r"bad.csv line 4: t = .*must be greater") as err:
        read_log(bad, pl)
    assert "\n" not in str(err.value)
    bad.write_text(text[0].replace("u2", "tau") + "\n" + "\n".join(text[1:]) + "\n")
    with pytest.raises(ConfigError, match="column 'u2' missing"):
        read_log(bad, pl)


def test_rotor_and_friction_predict_the_real_robot_longer():
    """The C.1 swing-up (a real log): from starts every 0.5 s, the replay with DFKI's model 1.0
    stays within 0.05 rad more than twice as long (median) as the same model without its rotor
    and friction (the leaderboard's dfki_c1)."""
    from dipc.logs import read_log
    from dipc.replay import prediction_horizons

    pl = dipc.plant("double_pendulum")
    log = read_log(C1_LOG, pl)
    full = prediction_horizons(log, pl, pl.preset("dfki_c1_model_1_0"))["median_time_within_tol"]
    bare = prediction_horizons(log, pl, pl.preset("dfki_c1"))["median_time_within_tol"]
    assert full > 2 * bare and full > 0.15


def test_replay_from_the_cli(tmp_path):
    import json

    from click.testing import CliRunner

    from dipc.cli import cli

    out = tmp_path / "rep"
    args = ["replay", str(C1_LOG), "--plant", "double_pendulum", "--params",
            str(DFKI / "c1_model_1.0.yml"), "--out", str(out), "--from", "1", "--horizon", "1"]
    res = CliRunner().invoke(cli, args)
    assert res.exit_code == 0, res.output
    m = json.loads((out / "replay.json").read_text())
    assert (out / "replay.png").stat().st_size > 10_000
    from dipc.logs import read_log
    from dipc.replay import replay

    pl = dipc.plant("double_pendulum")
    want = replay(read_log(C1_LOG, pl), pl, pl.preset("dfki_c1_model_1_0"), 1.0, 1.0)
    assert m["time_within_tol"] == want.within and m["samples"] == len(want.t)
    again = CliRunner().invoke(cli, args)
    assert again.exit_code == 2 and "already exists" in again.output
    bad = CliRunner().invoke(cli, args[:-4] + ["--from", "99", "--force"])
    assert bad.exit_code == 2 and "from = 99.0: must be within" in bad.output


def test_what_simulate_writes_reads_back_as_a_log(tmp_path, rng):
    """A run's record (Trajectory.save / to_csv, what dipc simulate --out writes) is a log:
    both files give the record's arrays; the last row's input (NaN after a stop) is allowed."""
    from dipc.logs import read_log
    from dipc.trajectory import Trajectory

    pl = dipc.plant("pendubot")
    n = 50
    inputs = rng.uniform(-1, 1, (n, 1))
    inputs[-1] = np.nan
    tr = Trajectory(t=np.arange(n) * 0.002, states=rng.uniform(-1, 1, (n, 4)), inputs=inputs,
                    modes=np.zeros(n, dtype=np.int64), mode_names=("open_loop",),
                    scenario={"plant": "pendubot", "state_names": list(pl.state.names),
                              "input_names": list(pl.inputs.names)})
    for path in (tr.save(tmp_path / "trajectory.npz"), tr.to_csv(tmp_path / "trajectory.csv")):
        log = read_log(path, pl)
        np.testing.assert_array_equal(log.t, tr.t)
        np.testing.assert_array_equal(log.states, tr.states)
        np.testing.assert_array_equal(log.inputs[:-1], tr.inputs[:-1])
    with pytest.raises(ConfigError, match="^plant = 'double_pendulum': must be the record's"):
        read_log(tmp_path / "trajectory.npz", dipc.plant("double_pendulum"))
