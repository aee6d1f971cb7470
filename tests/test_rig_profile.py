"""A rig profile from a log (dipc.logs.rig_profile, dipc profile): measured on logs whose rig is
known independently of the code.

* A log simulated here with numpy: positions rounded to a known encoder step, velocities their
  backward difference, a torque that follows the command k samples late with gain g plus
  Gaussian noise, a loop of 2 ms with a few late periods. The backward difference of positions
  rounded to a step q has the velocity noise q/(dt·√6) (two independent errors, each uniform
  over q: variance q²/12 each).
* DFKI's C.1 swing-up log, with the facts the data's source states (measured outside this
  code): positions quantized at 3.815e-4 rad, the logged velocity the backward difference of
  the positions, the measured torque about 2 samples behind the command, a 2.000 ms loop. The
  step is the motors' 16-bit position over ±12.5 rad (the mini-cheetah / CubeMars CAN protocol,
  span / (2¹⁶ − 1)) = 25/65535 rad — not 2π/16384 (= 3.835e-4, an encoder of 2¹⁴ counts).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from _cli import one_line_error, run
from dipc import boxes
from dipc.data import DFKI
from dipc.logs import RunLog, read_dfki, rig_profile

SWINGUP = DFKI / "c1_20230629-154220-swingup.csv.gz"
STEP = 2 * math.pi / 4096
DT = 0.002
LAGS, GAIN, TAU_NOISE = (3, 5), (0.8, 1.1), 0.01
LATE = (500, 1200, 2500)


def _simulated(n=3000, seed=1, quantize=True, backward=True):
    rng = np.random.default_rng(seed)
    steps = np.full(n - 1, DT)
    steps[list(LATE)] = 0.0035
    t = np.concatenate([[0.0], np.cumsum(steps)])
    q = np.column_stack([0.8 * np.sin(2 * np.pi * 0.7 * t) + 0.3 * np.sin(2 * np.pi * 1.9 * t + 1),
                         0.5 * np.sin(2 * np.pi * 1.3 * t + 2)])
    if quantize:
        q = np.round(q / STEP) * STEP
    if backward:
        v = np.vstack([np.zeros((1, 2)), np.diff(q, axis=0) / steps[:, None]])
    else:
        v = np.gradient(q, t, axis=0)
    cmd = np.repeat(rng.normal(size=(n // 5 + 1, 2)), 5, axis=0)[:n] + 0.2 * rng.normal(size=(n, 2))
    meas = np.zeros((n, 2))
    for j in range(2):
        meas[LAGS[j]:, j] = GAIN[j] * cmd[:n - LAGS[j], j]
    meas += TAU_NOISE * rng.normal(size=(n, 2))
    states = np.column_stack([q[:, 0], v[:, 0], q[:, 1], v[:, 1]])
    extra = {"tau_meas1": meas[:, 0], "tau_meas2": meas[:, 1]}
    return RunLog(t, states, cmd, "double_pendulum", "simulated", extra)


def test_a_simulated_log_gives_back_its_rig():
    p = rig_profile(_simulated())
    assert p.quantum == pytest.approx((STEP, STEP), rel=1e-9)
    assert p.velocity == "difference"
    assert p.velocity_noise == pytest.approx([STEP / (DT * math.sqrt(6))] * 2, rel=0.15)
    assert p.period == pytest.approx(DT, rel=1e-12)
    assert p.late == len(LATE) and p.longest == pytest.approx(0.0035)
    assert p.lag == LAGS
    assert p.gain == pytest.approx(GAIN, rel=0.01)
    assert all(f > 0.99 for f in p.fit)
    table = p.rig_table((True, True))
    assert table["encoder_counts"] == pytest.approx([4096, 4096], rel=1e-9)
    assert table["compute_delay"] == max(LAGS) and table["estimator"] == "difference"


def test_other_velocities_and_exact_positions_are_told_apart():
    p = rig_profile(_simulated(quantize=False, backward=False))
    assert p.velocity == "other" and p.quantum == (0.0, 0.0)
    assert "estimator" not in p.rig_table((True, True))
    assert p.rig_table((True, True))["encoder_counts"] == [0.0, 0.0]


def test_dfki_c1_swingup_log_facts():
    p = rig_profile(read_dfki(SWINGUP))
    for q in p.quantum:
        assert float(f"{q:.4g}") == 3.815e-4                 # the data README, 3 figures+
        assert q == pytest.approx(25 / 65535, rel=1e-9)       # 16 bits over ±12.5 rad
        assert q != pytest.approx(2 * math.pi / 16384, rel=1e-3)
    assert p.velocity == "difference"
    assert p.lag == (2, 2)
    assert p.period == pytest.approx(0.002, abs=1e-6)
    assert p.longest < 0.0038 and p.late >= 1


def _dfki_csv(log, path):
    names = "time,pos_meas1,pos_meas2,vel_meas1,vel_meas2,tau_con1,tau_con2,tau_meas1,tau_meas2"
    s = log.states
    a = np.column_stack([log.t, s[:, 0] + 0.5 * math.pi, s[:, 2], s[:, 1], s[:, 3], log.inputs,
                         log.extra["tau_meas1"], log.extra["tau_meas2"]])
    np.savetxt(path, a, delimiter=",", header=names, comments="", fmt="%.17g")


def test_cli_writes_a_pendubot_profile_that_loads(tmp_path):
    log = tmp_path / "log.csv"
    _dfki_csv(_simulated(), log)
    out = tmp_path / "rig.toml"
    res = run("profile", log, "--plant", "pendubot", "--out", out, "-q")
    assert res.exit_code == 0, res.output
    box = boxes.load(str(out))
    assert box.plant == "pendubot"
    assert box.rig["encoder_counts"] == pytest.approx([4096, 4096], rel=1e-6)
    assert box.rig["compute_delay"] == LAGS[0]               # the pendubot drives joint 1 only
    assert box.rig["estimator"] == "difference"
    assert box.sim["control_rate"] == 500.0
    one_line_error(run("profile", log, "--plant", "pendubot", "--out", out), "already exists",
                   "--force")
    assert run("profile", log, "--plant", "pendubot", "--out", out, "--force", "-q").exit_code == 0
    one_line_error(run("profile", log, "--plant", "pendubot", "--out", tmp_path / "r.txt"),
                   "--out", ".toml")
    one_line_error(run("profile", log, "--plant", "nope", "--out", tmp_path / "n.toml"), "--plant")
    one_line_error(run("profile", tmp_path / "missing.csv", "--plant", "pendubot", "--out",
                       tmp_path / "m.toml"), "LOG")


def test_shipped_profile_is_the_command_on_the_shipped_log(tmp_path):
    out = tmp_path / "again.toml"
    assert run("profile", SWINGUP, "--plant", "pendubot", "--out", out, "-q").exit_code == 0
    shipped = tomllib.loads((boxes.HERE / "dfki_c1_measured.toml").read_text(encoding="utf-8"))
    again = tomllib.loads(out.read_text(encoding="utf-8"))
    assert shipped["rig"] == again["rig"] and shipped["sim"] == again["sim"]
    assert shipped["plant"] == "pendubot"
    head = (boxes.HERE / "dfki_c1_measured.toml").read_text(encoding="utf-8").splitlines()[1]
    assert "dipc profile" in head and "c1_20230629-154220-swingup.csv.gz" in head


def test_a_plant_box_rig_reaches_the_scenario():
    from dipc.plant_scenario import from_dict

    sc = from_dict({"plant": {"kind": "pendubot"}, "controller": {"kind": "impulse"}})
    box = boxes.load("dfki_c1_measured")
    run_sc = sc.with_overrides(box.overrides_for(sc))
    rig = run_sc.sim.rig
    assert rig.compute_delay == 2 and rig.estimator == "difference"
    assert rig.encoder_counts == pytest.approx((65535 * 2 * math.pi / 25,) * 2, rel=1e-6)
    assert from_dict(run_sc.to_dict()).sim.rig == rig        # written and read back


def test_a_plant_benchmark_by_default_skips_a_profile_without_rules():
    from dipc.benchmark import check_boxes

    assert "dfki_c1_measured" in boxes.names("pendubot")
    assert [b.name for b in check_boxes((), "pendubot")] == ["dfki"]


def test_dipc_own_log_without_rates_or_torque(tmp_path):
    """dipc's log format (t, positions, inputs; rates optional): the step and the loop are
    measured, the rates (central differences of the positions) are not the backward
    difference, and without a measured torque no delay is claimed."""
    import dipc
    from dipc.logs import read_log

    log = _simulated()
    path = tmp_path / "own.csv"
    a = np.column_stack([log.t, log.states[:, 0], log.states[:, 2], log.inputs[:, 0]])
    np.savetxt(path, a, delimiter=",", header="t,th1,th2,u1", comments="", fmt="%.17g")
    p = rig_profile(read_log(path, dipc.plant("pendubot")))
    assert p.quantum == pytest.approx((STEP, STEP), rel=1e-9)
    assert p.velocity == "other" and p.lag is None and p.late == len(LATE)
    assert "compute_delay" not in p.rig_table((True, True))
