"""Friction at the passive joint in the method's energy bookkeeping (issue 21).

The friction budget (:mod:`dipc.controllers._friction_budget`) predicts the energy the passive
joint's Coulomb and viscous friction take from link 2 over the coast to the top. The truth here
is a second integrator (scipy's DOP853) of the plant with link 1 and the cart held: link 2's
acceleration from the plant's own passive row (``model.inverse_dynamics`` with ẍ = θ̈1 = 0)
plus the joint's friction torque over J2 = I2 + m2·d2², its energy the plant's E2 (eq. (9)).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import dipc
from dipc import _physics as ph
from dipc import model
from dipc.controllers import _friction_budget as fb

P = dipc.PAPER
PA = P.as_array()
J2 = P.I2 + P.m2 * P.d2**2
MGD = P.m2 * P.g * P.d2
TH1 = 0.5 * math.pi + 0.1    # link 1 held a little past upright


def _state(psi, w):
    return np.array([0.0, 0.0, TH1, 0.0, psi - TH1, w])


def _held_coast(psi0, w0, c, b):
    """(E2 at the start, E2 when link 2 is first upright) of the held plant with friction."""
    s = 1.0 if w0 >= 0 else -1.0
    dist = (s * (0.5 * math.pi - psi0)) % (2 * math.pi)

    def rhs(t, z):
        st = _state(z[0], z[1])
        th2dd = model.inverse_dynamics(P, st, 0.0, 0.0)[2]
        fr = c * math.tanh(z[1] / ph.V_STICK) + b * z[1]      # the rig's joint friction
        return [z[1], th2dd - fr / J2]

    def top(t, z):
        return s * (z[0] - psi0) - dist
    top.terminal = True

    def stalled(t, z):
        return z[1] * s
    stalled.terminal = True

    sol = solve_ivp(rhs, (0.0, 20.0), [psi0, w0], method="DOP853", rtol=1e-11, atol=1e-12,
                    events=(top, stalled))
    e0 = ph.link2_energy(PA, *_state(psi0, w0))
    if sol.t_events[0].size == 0:
        return e0, None
    z = sol.y_events[0][0]
    return e0, ph.link2_energy(PA, *_state(z[0], z[1]))


def test_the_held_plant_is_a_physical_pendulum_about_joint_2():
    """The reduction the budget rests on: with link 1 and the cart held, link 2's acceleration is
    −m2·g·d2·cos ψ / J2 and its energy ½·J2·ψ̇² + m2·g·(l1·sin θ1 + d2·sin ψ)."""
    for psi, w in [(0.3, 2.0), (-2.0, -5.0), (3.0, 0.7)]:
        st = _state(psi, w)
        assert model.inverse_dynamics(P, st, 0.0, 0.0)[2] == pytest.approx(
            -MGD * math.cos(psi) / J2, rel=1e-12)
        e = 0.5 * J2 * w * w + P.m2 * P.g * (P.l1 * math.sin(TH1) + P.d2 * math.sin(psi))
        assert ph.link2_energy(PA, *st) == pytest.approx(e, rel=1e-12)


CASES = [  # (ψ0, direction, kinetic energy left at the top without friction [J])
    (-0.5 * math.pi + 0.3, 1.0, 0.05), (-0.5 * math.pi + 0.3, -1.0, 0.05),
    (0.2, 1.0, 0.02), (2.5, -1.0, 0.01), (1.0, -1.0, 0.03)]


@pytest.mark.parametrize("c,b,rtol", [(0.05, 0.0, 1e-9), (0.0, 2e-4, 2e-5), (0.02, 1e-4, 2e-5),
                                      (0.12, 0.0, 1e-9)])
@pytest.mark.parametrize("psi0,s,k_top", CASES)
def test_coast_loss_matches_an_integrated_coast_with_friction(psi0, s, k_top, c, b, rtol):
    """c·|Δψ| + b·∫ψ̇²dt over the coast to the upright, against the integrated plant: Coulomb
    alone exact (measured 2e-11: the integrator; the rig's tanh is 1 at these speeds), viscous
    friction to 2e-5 of the loss (24 RK4 steps in ψ; measured ≤ 7e-6)."""
    dist = (s * (0.5 * math.pi - psi0)) % (2 * math.pi)
    # enough energy to arrive: the potential still to climb, the Coulomb loss, then k_top
    kin = MGD * (1.0 - math.sin(psi0)) + c * dist + k_top + 0.6 * b * dist * 20.0
    w0 = s * math.sqrt(2.0 * kin / J2)
    e0, e_top = _held_coast(psi0, w0, c, b)
    assert e_top is not None
    loss = fb.dipc_coast_loss(PA, c, b, TH1, psi0 - TH1, w0)
    assert loss == pytest.approx(e0 - e_top, rel=rtol)
    if b == 0.0:
        assert loss == pytest.approx(c * dist, rel=1e-15)


def test_a_coast_that_falls_short_is_predicted_short():
    """With too little energy for the friction, link 2 turns back before the top (the integrated
    plant); the predicted top energy E0 − loss is then below the top's potential, so the
    termination E − loss ≥ E_T never ends the pumping there."""
    psi0, c, b = -0.5 * math.pi + 0.3, 0.05, 1e-4
    dist = 0.5 * math.pi - psi0
    w0 = math.sqrt(2.0 * (MGD * (1.0 - math.sin(psi0)) + 0.5 * c * dist) / J2)
    e0, e_top = _held_coast(psi0, w0, c, b)
    assert e_top is None                                      # it stalls
    v_top = P.m2 * P.g * (P.l1 * math.sin(TH1) + P.d2)
    assert e0 - fb.dipc_coast_loss(PA, c, b, TH1, psi0 - TH1, w0) < v_top


def test_no_friction_known_costs_nothing():
    assert fb.coast_loss(0.0, 0.0, J2, MGD, 0.3, 2.0) == 0.0
    assert fb.dipc_coast_loss(PA, 0.0, 0.0, TH1, 0.2, -3.0) == 0.0


@pytest.mark.parametrize("bad", [(-0.1, 0.0), (0.1,), (0.1, math.inf), "x", (True, 0.0)])
def test_bad_passive_friction_is_refused_naming_the_field(bad):
    from dipc.controllers.impulse import ImpulseSettings

    with pytest.raises(dipc.ConfigError, match="friction_joint2"):
        dipc.SwingUpConfig(friction_joint2=bad)
    with pytest.raises(dipc.ConfigError, match="friction_passive"):
        ImpulseSettings(friction_passive=bad)


def _first_coast_then(known: bool, c: float = 0.02) -> str:
    """The mode after the first coast of a swing-up from hanging at rest, the plant with
    Coulomb friction ``c`` at joint 2 (exact sensing), the controller knowing it or not."""
    from dipc import _control_core as cc
    from dipc.rig import Rig

    cfg = dipc.SwingUpConfig(friction_joint2=(c, 0.0) if known else (0.0, 0.0))
    ctrl = dipc.SwingUpController(P, cfg, control_rate=1000.0)
    tr = dipc.simulate(P, ctrl, (0.0, 0.0, -0.5 * math.pi, 0.0, 0.0, 0.0), 4.0,
                       dipc.SimConfig(rig=Rig(coulomb=(0.0, 0.0, c))))
    m = tr.modes.astype(int)
    coast = np.flatnonzero(m == cc.COAST)
    assert coast.size, "no coast"
    after = m[coast[0]:][m[coast[0]:] != cc.COAST]
    return cc.MODE_NAMES[after[0]] if after.size else "coast"


def test_a_known_passive_friction_makes_the_first_coast_reach_the_top():
    """0.02 N·m at joint 2 takes ~0.06 J over the coast (c·|Δψ|, ≫ the 0.012 J the energy
    tolerance allows): the frictionless bookkeeping ends the pumping too early and the first
    coast falls short (back to hold: a missed coast); with the friction in the target the first
    coast reaches the catch."""
    assert _first_coast_then(known=False) == "hold"
    assert _first_coast_then(known=True) == "balance"


def _coast_threshold(swing, y_of, mode, mode_field, coast):
    """The smallest rate v of the passive joint at which one sample of ``swing`` in a drive
    (``mode``) ends it into the coast, the rest of the state ``y_of(v)`` fixed (bisection)."""
    lo, hi = 0.0, 40.0

    def ends(v):
        swing.reset()
        swing.memory[mode_field] = mode
        swing(0.001, y_of(v))
        return int(swing.memory[mode_field]) == coast
    assert not ends(lo) and ends(hi)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ends(mid) else (mid, hi)
    return hi


def test_impulse_ends_the_pumping_later_by_exactly_the_coasts_coulomb_loss():
    """The general ``impulse`` on the pendubot: with Coulomb friction c known at the passive
    joint, the drive ends at a passive-link energy after the stop higher by c·D (D: the angle
    from link 2's absolute angle to upright, here 1.52 rad) than without — the termination
    E_n − stop loss − c·D ≥ E_nT. The energy after the stop is the plant's link-2 kinetic energy
    ½·M22·θ̇2⁺² with θ̇2⁺ = θ̇2 + M21·θ̇1/M22 (G4: joint 2's momentum does not jump)."""
    from dipc.controllers import _supervisor as sv
    from dipc.controllers.impulse import ImpulseSettings, ImpulseSwing
    from dipc.core.registry import plant as registered_plant

    pl = registered_plant("pendubot")
    th1, th1d, psi2, c = 0.5 * math.pi + 0.05, 0.5, 0.05, 0.1

    def y_of(v):
        return (th1, th1d, psi2 - th1, v)

    rates = []
    for fr in ((0.0, 0.0), (c, 0.0)):
        sw = ImpulseSwing(pl, pl.params, ImpulseSettings(friction_passive=fr), 1000.0, np.eye(4))
        rates.append(_coast_threshold(sw, y_of, sv.DRIVE_CCW, sv.S_MODE, sv.COAST))
    (m11, m12, m22), _ = pl.k.mass_bias(tuple(pl.params.as_array()), y_of(rates[0]))
    kin = [0.5 * m22 * (v + m12 * th1d / m22) ** 2 for v in rates]
    assert kin[1] - kin[0] == pytest.approx(c * (0.5 * math.pi - psi2), rel=1e-9)


def test_impulse_passive_energy_is_conserved_over_a_held_coast_with_a_rotor():
    """On a plant whose passive joint has a rotor (DFKI's C.1 model 1.0, friction removed),
    link 1 held, the passive pendulum's energy ½·M22·θ̇2² + V (M22 = I2 + m2·d2² + Ir2·gr2², the
    plant's passive row) is conserved; the E_n the controller reads (memory slot S_EN) must be
    that energy, or its coast's bookkeeping (frictionless or with the friction budget) is off by
    the rotor's share ½·Ir2·gr2²·Δ(θ̇2²)."""
    from dipc.controllers import _impulse_kernels as ik
    from dipc.controllers.impulse import ImpulseSettings, ImpulseSwing
    from dipc.core.registry import plant as registered_plant

    pl = registered_plant("pendubot")
    par = pl.preset("dfki_c1_model_1_0").replace(b1=0.0, b2=0.0, cf1=0.0, cf2=0.0)
    assert par.Ir2 * par.gr2**2 > 0.04 * (par.I2 + par.m2 * par.d2**2)   # a rotor that matters
    sw = ImpulseSwing(pl, par, ImpulseSettings(), 1000.0, np.eye(4))
    th1, e_held = 0.5 * math.pi + 0.1, 3.2
    j = par.I2 + par.m2 * par.d2**2 + par.Ir2 * par.gr2**2
    seen = []
    for psi2 in (-1.0, 0.0, 1.0, 1.4):   # the held pendulum at four points of one coast
        pot = par.m2 * par.g * (par.l1 * math.sin(th1) + par.d2 * math.sin(psi2))
        w = math.sqrt(2.0 * (e_held - pot) / j)
        sw.reset()
        sw(0.0, (th1, 0.0, psi2 - th1, w))
        seen.append(sw.memory[ik.S_EN])
    assert np.ptp(seen) < 1e-12 * e_held
