"""The dfki box and rules (dipc.dfki) against closed forms of known records, and the pendubot's
swing-up under them through the command line (the impulse controller, caught by the LQR)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import dipc
from _cli import one_line_error, run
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
    assert used >= {"approach", "hold", "brake", "balance"} and used & {"drive_ccw", "drive_cw"}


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
