"""The impulse method's shaped maneuvers (``ImpulseSettings.profile``, issue 22): the
rest-to-rest profiles against their closed forms, and a shaped maneuver of the pendubot under
the dfki rules against the impulse–momentum identity of the plant.

Truth: the closed forms of the minimum-jerk quintic s = 10τ³ − 15τ⁴ + 6τ⁵ and of the cycloid
s = τ − sin(2πτ)/(2π) (their values, rates and accelerations at the ends; the peak rate at
τ = ½: 15/8 and 2), integrated by SciPy's quadrature; and the angular momentum of the chain
about the base, written here from the links' centres of mass (H = Σ I_i·ω_i + m_i·r_i × v_i),
whose rate is the base torque less the gravity torque about the base (dH/dt = τ1 − ∂V/∂θ1:
θ1 is absolute and the kinetic energy does not depend on it).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

import dipc
from dipc import dfki
from dipc.boxes import load
from dipc.controllers import _impulse_kernels as ik

#: (code, the peak rate s'(½) of its closed form)
SHAPES = [(ik.P_QUINTIC, 15.0 / 8.0), (ik.P_CYCLOID, 2.0)]


@pytest.mark.parametrize("shape, peak", SHAPES)
def test_a_profile_is_rest_to_rest_and_its_impulse_is_the_momentum_change(shape, peak):
    s = lambda tau, i: ik.profile_point(shape, tau)[i]  # noqa: E731
    # rest to rest: at τ = 0 and 1 the fraction 0 and 1, no rate, no acceleration (no torque step)
    assert s(0.0, 0) == pytest.approx(0.0, abs=1e-12) and s(1.0, 0) == pytest.approx(1.0, abs=1e-12)
    for end in (0.0, 1.0):
        assert abs(s(end, 1)) < 1e-12 and abs(s(end, 2)) < 1e-12
    # the displacement is the integral of the rate, the rate that of the acceleration
    assert quad(lambda x: s(x, 1), 0.0, 1.0)[0] == pytest.approx(1.0, abs=1e-10)
    # the impulse of the acceleration over the maneuver is the change of rate: zero from rest to
    # rest; over the first half it is the peak rate of the closed form
    assert quad(lambda x: s(x, 2), 0.0, 1.0)[0] == pytest.approx(0.0, abs=1e-10)
    assert quad(lambda x: s(x, 2), 0.0, 0.5)[0] == pytest.approx(peak, abs=1e-10)
    assert s(0.5, 1) == pytest.approx(peak, abs=1e-12)
    # clamped outside [0, 1]: at rest before and after
    assert ik.profile_point(shape, -0.3) == ik.profile_point(shape, 0.0)
    assert ik.profile_point(shape, 1.7) == ik.profile_point(shape, 1.0)


def _momentum_and_gravity(p, x):
    """H about the base and ∂V/∂θ1 of the two-link chain (inertias about the centres of mass,
    angles from the horizontal, θ2 relative), from the states ``x`` (n, 4)."""
    m1, m2, l1, _, d1, d2, i1, i2, g = p[:9]
    th1, w1, th2, w2 = x.T
    w12 = w1 + w2
    h = (i1 + m1 * d1**2) * w1 + i2 * w12 + m2 * (l1**2 * w1 + d2**2 * w12
                                                 + l1 * d2 * np.cos(th2) * (w1 + w12))
    grav = g * ((m1 * d1 + m2 * l1) * np.cos(th1) + m2 * d2 * np.cos(th1 + th2))
    return h, grav


@pytest.mark.parametrize("profile", ["quintic", "cycloid"])
def test_a_shaped_maneuver_of_the_pendubot_ends_at_rest_at_the_edge(profile):
    """Under the dfki rules from hanging: each shaped maneuver brings link 1 from rest to rest at
    the edge of its interval in ``profile_time``, and over it ∫(τ1 − ∂V/∂θ1)·dt equals the
    change of the angular momentum about the base."""
    pl = dipc.plant("pendubot")
    p = pl.preset(dfki.PRESET)
    alpha, big_t = 0.45, 0.4
    s = {**dict(load("dfki").settings), "profile": profile, "profile_time": big_t,
         "alpha": alpha, "slew": 0.0}
    tr = dfki.run("impulse", params=p, **s)
    names = np.array(tr.mode_names)[tr.modes]
    dt = 0.002
    h, grav = _momentum_and_gravity(np.asarray(p.as_array(), float), tr.states)
    done = 0
    for a, b in zip(tr.mode_switches()[:-1], tr.mode_switches()[1:], strict=True):
        if a.data["mode"] not in ("drive_ccw", "drive_cw") or b.data["mode"] != "hold":
            continue
        i, j = round(a.time / dt), round(b.time / dt)
        assert (j - i) * dt == pytest.approx(big_t, abs=dt)
        assert set(names[i:j]) == {a.data["mode"]}
        # the torque is held over each sample (ZOH); gravity's torque by the trapezoid rule
        impulse = np.sum(tr.inputs[i:j, 0]) * dt - np.trapezoid(grav[i:j + 1], dx=dt)
        assert impulse == pytest.approx(h[j] - h[i], abs=2e-3 * np.max(np.abs(h[i:j + 1])))
        if np.max(np.abs(tr.inputs[i:j, 0])) >= 6.0 - 1e-9:
            continue        # the profile asked for more than the 6 N·m limit: not followed
        end = tr.states[j]
        assert abs(end[1]) < 0.05 * alpha / big_t          # at rest: 5 % of the mean rate
        edge = alpha if a.data["mode"] == "drive_ccw" else -alpha
        off = (end[0] - math.pi / 2 + math.pi) % (2 * math.pi) - math.pi   # θ1 is an angle:
        assert off == pytest.approx(edge, abs=0.02 * alpha)     # link 1 may have turned over
        done += 1
    assert done >= 2


def test_a_swing_up_after_the_runs_start_takes_the_reswing_profile():
    """The profile of a swing-up is ``profile`` when it starts with the run and
    ``reswing_profile`` when it starts later (the catch lost the pendulum: the Switch resets the
    swing-up then)."""
    from dipc.controllers.impulse import ImpulseSettings, ImpulseSwing

    pl = dipc.plant("pendubot")
    p = pl.preset(dfki.PRESET)
    s = ImpulseSettings(**{**dict(load("dfki").settings), "profile": "cycloid",
                           "reswing_profile": "quintic"})
    swing = ImpulseSwing(pl, p, s, 500.0, np.eye(4))
    for t, want in ((0.0, "cycloid"), (3.0, "quintic")):
        swing.reset()
        swing(t, pl.start)
        assert ik.PROFILES[int(swing.memory[ik.S_PROFILE])] == want
