"""The drive's kick for a sticking passive joint (issue 21; ``SwingUpConfig.drive_kick``).

With Coulomb friction c at joint 2, a link 2 at rest near hanging is held by the joint unless
the torque it would need to turn with link 1 exceeds c; there the coupling a23 = J2 +
m2·l1·d2·cos θ2 nearly vanishes (link 2 folded down from an upright link 1), so the paper's
slow drive (21) turns both links as one body and pumps nothing. The truth here: the torque a
stuck link 2 needs, from the SymPy chain's M and h (``dipc.plants.generated.dipc``, another
derivation than the hand-written eqs. (3)–(4) the kernel uses), and in closed loop link 2's own
motion and its energy written out from the body (½·m2·|v|² + ½·I2·ω² + m2·g·height).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import dipc

P = dipc.PAPER
C = 0.05   # joint 2's Coulomb level [N·m]


def _chain_stuck_torque(par, s, xdd, th1dd):
    """The joint-2 torque that keeps θ̈2 = 0 under (ẍ, θ̈1): the chain's passive row."""
    from dipc.plants.generated import dipc as chain

    m, h = chain.mass_bias.py_func(tuple(par), tuple(s))
    return m[2] * xdd + m[4] * th1dd + h[2]


def _kick_cfg(kick):
    from dipc.controllers.albahkali import _core as cc

    cfg = np.zeros(cc.N_CFG)
    cfg[cc.C_FC_2], cfg[cc.C_KICK] = C, kick
    return cfg


def test_the_kick_asks_a_stuck_link_2_for_kick_times_c_the_drives_way():
    """At random states with link 2 at rest (θ̇2 = 0) and a drive too weak to move it: the
    kicked θ̈1 makes the chain's stuck torque exactly ±2·c, keeps the drive's sign and is
    larger; a drive that already asks for more, or a kick of 0, is kept as it is."""
    from dipc.controllers.albahkali._core import KICK_ACC, kicked_acceleration

    pa = P.as_array()
    rng = np.random.default_rng(2112)
    kicked = 0
    for _ in range(200):
        x, xd, th1, th1d = rng.uniform(-0.2, 0.2), rng.uniform(-1, 1), rng.uniform(-4, 4), \
            rng.uniform(-3, 3)
        th2 = rng.uniform(-np.pi, np.pi)
        xdd, a1 = rng.uniform(-0.5, 0.5), rng.uniform(-3, 3)
        s = (x, xd, th1, th1d, th2, 0.0)
        before = _chain_stuck_torque(pa, s, xdd, a1)
        got = kicked_acceleration(pa, _kick_cfg(2.0), x, xd, th1, th1d, th2, xdd, a1)
        assert kicked_acceleration(pa, _kick_cfg(0.0), x, xd, th1, th1d, th2, xdd, a1) == a1
        if abs(before) >= 2 * C:
            assert got == a1
            continue
        assert got * a1 >= 0 and abs(got) >= abs(a1)
        if abs(got) < KICK_ACC:
            kicked += 1
            assert abs(_chain_stuck_torque(pa, s, xdd, got)) == pytest.approx(2 * C, rel=1e-9)
    assert kicked > 30   # of 200: the check above ran on enough kicked drives


def _link2_energy(s):
    """Link 2's energy from the body: its centre of mass at (x + l1·cos θ1 + d2·cos(θ1 + θ2),
    l1·sin θ1 + d2·sin(θ1 + θ2)), angles from the horizontal (the paper's convention)."""
    x, xd, th1, th1d, th2, th2d = s
    w = th1d + th2d
    vx = xd - P.l1 * math.sin(th1) * th1d - P.d2 * math.sin(th1 + th2) * w
    vy = P.l1 * math.cos(th1) * th1d + P.d2 * math.cos(th1 + th2) * w
    y = P.l1 * math.sin(th1) + P.d2 * math.sin(th1 + th2)
    return 0.5 * P.m2 * (vx * vx + vy * vy) + 0.5 * P.I2 * w * w + P.m2 * P.g * y


def _from_folded(kick):
    """4 s from link 1 at π/2 + 0.16 (the approach's end at α 0.4) with link 2 folded down
    (θ2 = π) at rest, 0.05 N·m of Coulomb friction at joint 2 known, exact sensing."""
    from dipc.rig import Rig

    cfg = dipc.SwingUpConfig(friction_joint2=(C, 0.0), alpha=0.4, drive_kick=kick)
    ctrl = dipc.SwingUpController(P, cfg, control_rate=1000.0)
    start = (0.0, 0.0, 0.5 * math.pi + 0.16, 0.0, math.pi, 0.0)
    return dipc.simulate(P, ctrl, start, 4.0, dipc.SimConfig(rig=Rig(coulomb=(0.0, 0.0, C)),
                                                             rail=0.3))


def test_without_the_kick_a_stuck_link_2_is_never_pumped_and_with_it_it_is():
    """Without the kick link 2 stays within 0.05 rad of folded and gains under 0.01 J in 4 s
    (the drives turn it with link 1); with drive_kick 2 it breaks loose (more than 1 rad from
    folded) and gains more than 0.4 J (E2T, the top's energy, is 0.615 J)."""
    for kick, moves in ((0.0, False), (2.0, True)):
        tr = _from_folded(kick)
        assert tr.stop_reason == "duration"
        e = np.array([_link2_energy(s) for s in tr.states[::10]])
        swing = np.abs(tr.states[:, 4] - math.pi).max()
        if moves:
            assert swing > 1.0 and e.max() - e[0] > 0.4
        else:
            assert swing < 0.05 and e.max() - e[0] < 0.01


# ---- the locked catch only where the joint holds link 2 (SwingUpConfig.lock_band) -----------

def _locked(c, band):
    from dipc.controllers.albahkali import _core as cc

    cfg = dipc.SwingUpConfig(friction_joint2=(c, 0.0), lock_angle=0.3, lock_band=band)
    return dipc.SwingUpController(P, cfg, control_rate=1000.0).cfg[cc.C_LOCK_ANGLE] > 0


def test_the_locked_catch_is_kept_for_a_joint_that_holds_link_2_over_lock_band():
    """Link 2's weight pulls with m2·g·d2·sin ψ at ψ from upright: a joint with Coulomb level c
    holds it over |ψ| ≤ asin(c/(m2·g·d2)) (0.0862 rad at 0.02 N·m, 0.2167 at 0.05 on the
    paper's plant). lock_band 0.15 keeps the locked catch at 0.05 N·m and not at 0.02, and just
    above and below c = m2·g·d2·sin 0.15 it turns on and off; lock_band 0 keeps it always."""
    w = P.m2 * P.g * P.d2
    assert math.asin(0.02 / w) == pytest.approx(0.0862, abs=1e-4)
    assert _locked(0.05, 0.15) and not _locked(0.02, 0.15)
    edge = w * math.sin(0.15)
    assert _locked(edge * (1 + 1e-9), 0.15) and not _locked(edge * (1 - 1e-9), 0.15)
    assert _locked(0.01, 0.0) and _locked(1.0, 0.5 * math.pi)


def test_a_narrow_band_catches_with_the_full_lqr_bit_for_bit():
    """At 0.02 N·m (a band of 0.086 rad) with lock_band 0.15 the balance is the full LQR's:
    the same states as with no lock at all, from a start near upright with link 2 slipping."""
    from dipc.rig import Rig

    start = (0.0, 0.0, 0.5 * math.pi - 0.05, 0.0, 0.1, 0.5)
    runs = []
    for lock in ({}, {"lock_angle": 0.3, "lock_band": 0.15}):
        cfg = dipc.SwingUpConfig(friction_joint2=(0.02, 0.0), **lock)
        ctrl = dipc.SwingUpController(P, cfg, control_rate=1000.0)
        runs.append(dipc.simulate(P, ctrl, start, 1.0,
                                  dipc.SimConfig(rig=Rig(coulomb=(0.0, 0.0, 0.02)), rail=0.3)))
    np.testing.assert_array_equal(runs[0].states, runs[1].states)


# ---- the bound locked gain where the hold binds (SwingUpConfig.lock_bound_torque) -----------

def test_the_bound_gain_acts_only_where_the_locked_gain_asks_more_than_the_hold():
    """lock_hold 0.5, lock_bound_torque 0.05: at states with link 2 stuck near upright, where
    the locked gain's inputs ask joint 2 (the SymPy chain's torque) for at most 0.5·c the
    inputs are the locked gain's; where they ask more they are the bound gain's (its torque
    weight 0.05 N·m, the cart's ×10: ``locked_design``, tested against the independent locked
    plant in test_locked_catch.py), held within 0.5·c; the bound gain asks the joint for less
    per radian of link 1's error than the locked one."""
    from dipc.controllers.albahkali import _core as cc
    from dipc.controllers.albahkali.locked import locked_design
    from test_locked_catch import _chain_locked_torque

    q = (22.222222222222222, 1.0, 25.0, 0.25, 25.0, 0.04)
    cfg = dipc.SwingUpConfig(friction_joint2=(C, 0.0), lock_angle=0.3, lock_hold=0.5,
                             lock_bound_torque=0.05, lqr_q=q)
    ctrl = dipc.SwingUpController(P, cfg, control_rate=1000.0)
    kl = locked_design(P, q, cfg.lqr_r, 1000.0, 0.1, 3.0)
    kb = locked_design(P, q, cfg.lqr_r, 1000.0, 0.05, 10.0)
    np.testing.assert_array_equal(ctrl.cfg[cc.C_KB:cc.C_KB + 8], kb.ravel())
    pa, shift = P.as_array(), ctrl.cfg[cc.C_LOCK_SHIFT]
    rng = np.random.default_rng(7)
    seen = set()
    for _ in range(100):
        x, xd, e1, w1, th2 = rng.uniform(-0.05, 0.05), rng.uniform(-0.2, 0.2), \
            rng.uniform(-0.15, 0.15), rng.uniform(-0.5, 0.5), rng.uniform(-0.015, 0.015)
        y = (x, xd, 0.5 * math.pi + e1, w1, th2, 0.0)
        e = np.array([x, xd, e1 - shift * th2, w1])
        u = cc.slip_aware_inputs(pa, ctrl.cfg, np.zeros(cc.N_STATE), y, th2)
        asked = _chain_locked_torque(pa, y, -kl @ e)
        if abs(asked) <= 0.5 * C:
            np.testing.assert_allclose(u, -kl @ e, rtol=1e-12, atol=1e-12)
            seen.add("locked")
        else:
            ub = -kb @ e
            fb = _chain_locked_torque(pa, y, ub)
            assert abs(_chain_locked_torque(pa, y, u)) == pytest.approx(min(abs(fb), 0.5 * C),
                                                                        rel=1e-9)
            if abs(fb) <= 0.5 * C:
                np.testing.assert_allclose(u, ub, rtol=1e-12, atol=1e-12)
            seen.add("bound")
    assert seen == {"locked", "bound"}
    d = np.array([0.0, 0.0, 0.01, 0.0])   # 0.01 rad of link 1, nothing else
    y0 = (0.0, 0.0, 0.5 * math.pi + 0.01, 0.0, 0.0, 0.0)
    assert abs(_chain_locked_torque(pa, y0, -kb @ d)) < abs(_chain_locked_torque(pa, y0, -kl @ d))


@pytest.mark.slow
def test_the_benchmarks_kick_set_meets_the_issues_target():
    """The issue's target, as its rule reads: the DIPC under ``realistic`` with 0.05 N·m of
    Coulomb friction at both joints, known to the controller, ≥ 90 % of random starts at rest
    caught at least 2 s before the end of 15 s and upright within 0.05 rad — with the
    benchmark's ``--kick`` set (benchmarks/friction_joint2.py KICKED) on its five seeds
    (docs/real-data.md, "The catch's level": 185/200; 174/200 before catch_level 1.2, x_tol
    0.03)."""
    import os
    import sys

    sys.path.insert(0, os.path.join(os.path.dirname(__file__), os.pardir, "benchmarks"))
    import friction_joint2 as fj

    ok = np.concatenate([fj.run(0.05, both=True, known=True, kick=True, seed=s)
                         for s in (fj.SEED, 1, 2, 3, 4)])
    assert ok.size == 200 and ok.mean() >= 0.9
