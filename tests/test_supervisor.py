"""The algorithm of Sec. V end to end: what each phase must do, from every kind of start."""

from __future__ import annotations

import math

import numpy as np
import pytest

import dipc
from dipc import _control_core as cc
from dipc import control, metrics, model

P = dipc.PAPER
PI = math.pi

#: The documented start classes (docs/decisions.md) and the time by which each must balance.
START_CLASSES = {
    "paper (34)": ((0, 0, 1.45, 0, -2 * PI / 3, 0), 4.0),
    "both links hanging": ((0, 0, -PI / 2, 0, 0, 0), 6.0),
    "cart away from the origin": ((0.5, 0, 1.45, 0, -2 * PI / 3, 0), 8.0),
    "cart away and everything moving": ((-0.8, 0.5, 0.3, 1.0, 1.0, -2.0), 8.0),
    "link 2 hanging at rest below an upright link 1": ((0, 0, PI / 2, 0, PI, 0), 10.0),
    "link 2 spinning above E2T": ((0, 0, PI / 2, 0, 0.3, 15.0), 6.0),
    "link 2 spinning fast the other way": ((0, 0, 1.5, 0, 2.0, -20.0), 6.0),
    "link 1 horizontal, at rest": ((0, 0, 0.0, 0, 0, 0), 6.0),
    "link 1 hanging, link 2 up": ((0, 0, -PI / 2, 0, PI, 0), 8.0),
    "already near the upright": ((0.05, 0, PI / 2 + 0.05, 0, -0.05, 0), 0.5),
}

#: Random starts: uniform in this box (x [m], ẋ [m/s], θ1, θ̇1, θ2 [rad], θ̇2 [rad/s]).
RANDOM_BOX = (np.array([-0.5, -0.5, -PI, -2.0, -PI, -10.0]), np.array([0.5, 0.5, PI, 2.0, PI, 10.0]))


def run(start, duration=8.0, config=None, sim=None, pushes=()):
    c = dipc.sim.swingup_controller(P, config, sim)
    tr = dipc.simulate(P, c, start, duration, sim, pushes=pushes)
    return c, tr


@pytest.fixture(scope="module")
def paper_run():
    return run(dipc.PAPER_START, 6.0)


def test_paper_scenario_ends_balanced_with_the_cart_held(paper_run):
    c, tr = paper_run
    m = metrics.summary(tr, P)
    assert m["success"], m
    assert m["maneuvers"] >= 2
    assert m["t_pump_end"] < m["t_balance"]
    before = tr.t <= m["t_balance"]
    assert np.max(np.abs(tr.states[before, 0])) < 1e-3  # within 1 mm of the origin until balance
    assert tr.mode_switches()[0].time == 0.0
    for e in tr.mode_switches():
        assert set(e.data) == {"mode", "E2"} and e.data["mode"] in control.MODE_NAMES


def test_catch_happens_inside_the_catch_region(paper_run):
    c, tr = paper_run
    for e in tr.mode_switches():
        if e.data["mode"] == "balance":
            i = int(np.searchsorted(tr.t, e.time))
            assert c.cost_to_go(tr.states[i]) <= c.config.catch_level


def test_link1_stays_inside_the_interval_while_pumping(paper_run):
    c, tr = paper_run
    alpha = c.config.alpha
    names = np.array(tr.mode_names)[tr.modes]
    pumping = np.isin(names, ["hold", "drive_ccw", "drive_cw", "brake", "coast", "drain_ccw", "drain_cw"])
    phi = np.remainder(tr.states[pumping, 2] - PI / 2 + PI, 2 * PI) - PI
    assert np.max(np.abs(phi)) <= alpha + 1e-3


def test_each_maneuver_starts_from_rest_the_way_case1_accelerates(paper_run):
    """ERRATA 10: counter-clockwise when Case I would accelerate link 1 that way from rest."""
    c, tr = paper_run
    for e in tr.mode_switches():
        if e.data["mode"] not in ("drive_ccw", "drive_cw"):
            continue
        i = int(np.searchsorted(tr.t, e.time))
        s = tr.states[i]
        assert abs(s[3]) < 2 * c.config.rest_tol  # from rest
        _, a1 = control.case1_accelerations(P, s, c.config.k1, c.config.k2)
        assert (a1 > 0) == (e.data["mode"] == "drive_ccw")
        assert np.sign(tr.states[i + 5, 3]) == (1 if e.data["mode"] == "drive_ccw" else -1)


def _segments(tr):
    return metrics.mode_segments(tr)


def test_e2_rises_over_each_maneuver_as_errata_7_predicts():
    """With the cart held, E2(t) − E2(start) = ½(1 + k1)·m2·l1²·θ̇1(t)² during Case I.

    The identity holds for the continuous law; sampled with a zero-order hold it holds to
    O(1/f). At 10 kHz the deviation is below 0.2 % of the maneuver's gain, and halving the
    period halves it (first order in the sampling period)."""
    worst = {}
    for rate in (5000.0, 10000.0):
        c, tr = run(dipc.PAPER_START, 1.5, sim=dipc.SimConfig(control_rate=rate, substeps=1))
        E2 = model.link2_energy(P, tr.states)
        rel = []
        for name, i, j in _segments(tr):
            if not name.startswith("drive"):
                continue
            pred = 0.5 * (1 + c.config.k1) * P.m2 * P.l1**2 * tr.states[i:j + 1, 3] ** 2
            gain = E2[j] - E2[i]
            assert gain > 0
            rel.append(np.max(np.abs(E2[i:j + 1] - E2[i] - pred)) / gain)
        assert len(rel) >= 2
        worst[rate] = max(rel)
    assert worst[10000.0] < 2e-3
    assert worst[10000.0] < 0.7 * worst[5000.0]


def test_net_gain_of_a_maneuver_matches_errata_7():
    """Net gain after the stop: ½·m2·l1²·(k1 + m2·d2²·C2²/(I2 + m2·d2²))·(θ̇1⁻)²."""
    c, tr = run(dipc.PAPER_START, 1.5, sim=dipc.SimConfig(control_rate=10000.0, substeps=1))
    E2 = model.link2_energy(P, tr.states)
    seg = _segments(tr)
    j2 = P.I2 + P.m2 * P.d2**2
    checked = 0
    for (name, i, j), (nxt, _, k) in zip(seg, seg[1:], strict=False):
        if name.startswith("drive") and nxt == "brake":
            s = tr.states[j]
            pred = 0.5 * P.m2 * P.l1**2 * (c.config.k1 + P.m2 * P.d2**2 * math.cos(s[4]) ** 2 / j2) * s[3] ** 2
            assert E2[k] - E2[i] == pytest.approx(pred, rel=0.05)
            checked += 1
    assert checked >= 2


def _hold_leaks(rate, zoh_correction=True):
    """Largest change of E2 over a hold (after the brake's 5/k3 tail), for a control rate."""
    cfg = dipc.SwingUpConfig(zoh_correction=zoh_correction)
    c, tr = run(dipc.PAPER_START, 1.5, config=cfg, sim=dipc.SimConfig(control_rate=rate))
    E2 = model.link2_energy(P, tr.states)
    settle = 5.0 / c.config.k3
    leaks = []
    for name, i, j in _segments(tr):
        if name == "hold":
            sel = tr.t[i:j] >= tr.t[i] + settle
            if sel.sum() > 10:
                leaks.append(np.ptp(E2[i:j][sel]))
    assert len(leaks) >= 2
    return max(leaks)


def test_e2_is_constant_while_link1_is_held():
    """While link 1 and the cart are held, Ė2 = F·l1·θ̇1 + ẋ·F_X = 0 (eq. (11), ERRATA 8): at
    the default 1 kHz every hold keeps E2 within 1e-6 J (measured 4.9e-7).

    That needs the held inputs corrected over the sample (``zoh_correction``): the inputs of
    the sampling instant, held while link 2 moves, leave θ̇1 and ẋ residues of order 1/f and
    leak E2 (measured 3.9e-5 J at 1 kHz), a leak that falls with the control rate."""
    assert _hold_leaks(1000.0) < 1e-6
    literal = {f: _hold_leaks(f, zoh_correction=False) for f in (1000.0, 10000.0)}
    assert literal[1000.0] > 1e-5
    assert literal[10000.0] < literal[1000.0] / 5
    assert _hold_leaks(10000.0) < literal[10000.0] / 100


@pytest.mark.parametrize("name", list(START_CLASSES))
def test_every_start_class_ends_balanced(name):
    start, t_max = START_CLASSES[name]
    c, tr = run(start, t_max + 4.0)
    m = metrics.summary(tr, P)
    assert m["success"], (name, m)
    assert m["t_balance"] <= t_max, (name, m["t_balance"])


def test_random_starts_end_balanced():
    rng = np.random.default_rng(20261212)
    starts = rng.uniform(*RANDOM_BOX, size=(200, 6))
    r = dipc.simulate_many(starts, duration=15.0)
    assert r["success"].all(), starts[~r["success"]]


@pytest.mark.parametrize("u1_max,u2_max", [(22.3, 6.35), (math.inf, 6.35), (11.15, 3.175)])
def test_actuator_limits_are_respected_and_it_still_balances(u1_max, u2_max):
    """Limits at (and below) the paper's peaks: the controller knows them and keeps holding
    the cart when the torque saturates (without that, a torque limit alone made the cart run
    away: docs/decisions.md)."""
    sim = dipc.SimConfig(u1_max=u1_max, u2_max=u2_max)
    c, tr = run(dipc.PAPER_START, 12.0, sim=sim)
    assert c.config.u1_max == u1_max and c.config.u2_max == u2_max
    assert np.nanmax(np.abs(tr.inputs[:, 0])) <= u1_max
    assert np.nanmax(np.abs(tr.inputs[:, 1])) <= u2_max
    m = metrics.summary(tr, P)
    assert m["success"], m
    if math.isinf(u1_max):
        assert m["max_abs_x_before_balance"] < 1e-3


def test_no_coast_from_a_hold_whose_top_the_lqr_cannot_catch():
    """After a missed catch the supervisor pumps to the energy of link 2 upright over the held
    link 1. With a wide interval (α = 0.7) link 1 can be held so far from upright that this top
    lies outside the LQR's catch region: coasting from there missed every 1.6 s until the end
    (found by builtin:gains). The supervisor now brings link 1 upright first."""
    start = [0.0, 0.0, 1.408704474937757, 0.0, -1.654929883566325, 0.0]
    lim = dict(u1_max=22.3, u2_max=6.35)
    cfg = dipc.SwingUpConfig(k1=2.0, alpha=0.7, **lim)
    c, tr = run(start, 8.0, config=cfg, sim=dipc.SimConfig(**lim))
    segs = _segments(tr)
    for (a, _, _), (b, i, _) in zip(segs, segs[1:], strict=False):
        if a == "hold" and b == "coast":
            th1 = tr.states[i, 2]
            top = [tr.states[i, 0], 0.0, th1, 0.0, math.pi / 2 - th1, 0.0]
            assert cc.cost_to_go(c.P, *top) <= cfg.catch_level
    assert metrics.success(tr), [(n, round(float(tr.t[i]), 3)) for n, i, _ in segs]


def test_a_push_the_lqr_cannot_absorb_is_followed_by_a_new_swing_up():
    c, tr = run(dipc.PAPER_START, 14.0, pushes=[(4.0, (0, 0, 0, 0, 0, 12.0))])
    modes_after = [e.data["mode"] for e in tr.mode_switches() if e.time >= 4.0]
    assert modes_after[0] == "approach"  # the LQR lost it
    assert "coast" in modes_after and modes_after[-1] == "balance"
    assert c.memory[dipc.control.cc.S_N_LOST] >= 1
    assert metrics.success(tr)


def test_a_small_push_is_absorbed_by_the_lqr():
    c, tr = run(dipc.PAPER_START, 8.0, pushes=[(4.0, (0, 0, 0, 0, 0, 2.0))])
    assert [e.data["mode"] for e in tr.mode_switches() if e.time >= 4.0] == []
    assert metrics.success(tr)


def test_reset_makes_runs_repeatable():
    c = dipc.SwingUpController(P)
    a = dipc.simulate(P, c, dipc.PAPER_START, 3.0)
    b = dipc.simulate(P, c, dipc.PAPER_START, 3.0)
    assert np.array_equal(a.states, b.states)
    c.reset()
    assert c.mode == "init" and c.maneuvers == 0


@pytest.mark.parametrize("field,factor", [("m1", 1.3), ("d1", 1.3), ("m1", 0.7), ("m2", 1.3), ("I1", 1.5)])
def test_it_still_balances_when_the_plant_differs_from_the_model(field, factor):
    """Model mismatch: the controller is designed on PAPER, the plant has one parameter off.
    (With link 1 heavier than modelled the held link creeps at (torque error)/(J_eff·k3) and
    never reaches the rest tolerance: the brake therefore also ends after 10/k3.)"""
    plant = P.replace(**{field: getattr(P, field) * factor})
    c = dipc.SwingUpController(P)
    tr = dipc.simulate(P, c, dipc.PAPER_START, 8.0, plant=plant)
    assert metrics.success(tr), metrics.summary(tr, P)
