"""External torques in the compiled loop (``simulate_many_plant(disturbance=...)``, the stage
``dipc.loop._stages.disturb``): DFKI's perturbation rule (their ``Simulator.get_real_applied_u``:
added after the torque limit, held over the step, through the plant's actuation B), checked
against the pendubot's equations written out here, against runs of the summed input, and for a
passive joint's entry."""

from __future__ import annotations

import math

import numpy as np
import pytest

import dipc
from _held import held
from dipc.errors import ConfigError
from dipc.runs import simulate_many_plant

PL = dipc.plant("pendubot")
P = PL.preset("dfki_c1")
DT = 0.002
X0 = np.array([-math.pi / 2 + 0.3, 0.4, -0.2, -0.1])


def _run(duration, u=0.0, u_max=6.0, trajectories=None, **kw):
    # the constant torque u as the LQR with no gain (tests/_held.py: the loops test_dfki compiles)
    return simulate_many_plant(np.array([X0]), duration, plant="pendubot", controller=held(PL, (u,)),
                               params=P, control_rate=500.0, substeps=1, u_max=[u_max],
                               trajectories=trajectories, **kw)


def _rhs(s, tau):
    """The pendubot (θ1 from the horizontal, θ2 relative; inertias about the centres of mass):
    M(θ2)·q̈ + h(q, q̇) + G(q) = τ on both joints, Spong's form, written from the Lagrangian."""
    th1, w1, th2, w2 = s
    m1, m2, l1, d1, d2, i1, i2, g = P.m1, P.m2, P.l1, P.d1, P.d2, P.I1, P.I2, P.g
    c2, s2 = math.cos(th2), math.sin(th2)
    m11 = i1 + m1 * d1 ** 2 + i2 + m2 * (l1 ** 2 + d2 ** 2 + 2 * l1 * d2 * c2)
    m12 = i2 + m2 * (d2 ** 2 + l1 * d2 * c2)
    m22 = i2 + m2 * d2 ** 2
    h1 = -m2 * l1 * d2 * s2 * (2 * w1 * w2 + w2 ** 2)
    h2 = m2 * l1 * d2 * s2 * w1 ** 2
    g2 = m2 * d2 * g * math.cos(th1 + th2)
    g1 = (m1 * d1 + m2 * l1) * g * math.cos(th1) + g2
    qdd = np.linalg.solve([[m11, m12], [m12, m22]], [tau[0] - h1 - g1, tau[1] - h2 - g2])
    return np.array([w1, qdd[0], w2, qdd[1]])


def _rk4(s, tau, h):
    k1 = _rhs(s, tau)
    k2 = _rhs(s + h / 2 * k1, tau)
    k3 = _rhs(s + h / 2 * k2, tau)
    k4 = _rhs(s + h * k3, tau)
    return s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def test_a_disturbance_is_a_torque_held_over_each_step():
    """No motor torque, a pulse on joint 1 that changes every step: each step of the loop is an
    RK4 step of the pendubot's own equations with that step's torque held (τ = B·d: joint 1's)."""
    n = 60
    d = np.zeros((n, 2))
    d[:, 0] = 0.8 * np.exp(-((np.arange(n) * DT - 0.06) ** 2) / (2 * 0.02 ** 2))
    d[:, 1] = 2.0   # the passive joint's: B gives it nothing
    r = _run(n * DT, trajectories=1, disturbance=d)
    s, want = X0.copy(), [X0.copy()]
    for k in range(n):
        s = _rk4(s, (d[k, 0], 0.0), DT)
        want.append(s)
    np.testing.assert_allclose(r["states"][0][:n + 1], want, rtol=1e-10, atol=1e-12)
    assert np.max(np.abs(np.asarray(want)[-1] - _run(n * DT)["final_state"][0])) > 1e-3


def test_a_disturbance_adds_to_the_limited_input_and_is_not_limited():
    """d on the actuated joint with the input u: the run of the input u + d (dyadic numbers: the
    sum exact); with u at the limit, d still acts in full (u + d beyond the limit)."""
    d = np.full((250, 2), 0.5)
    a = _run(0.5, u=0.25, disturbance=d)["final_state"][0]
    np.testing.assert_array_equal(a, _run(0.5, u=0.75)["final_state"][0])
    over = _run(0.5, u=5.75, disturbance=np.full((250, 2), 2.0))["final_state"][0]
    np.testing.assert_array_equal(over, _run(0.5, u=7.75, u_max=8.0)["final_state"][0])
    clipped = _run(0.5, u=6.0)["final_state"][0]
    assert np.max(np.abs(over - clipped)) > 1e-2


def test_the_passive_joints_entry_has_no_effect():
    """DFKI's plant multiplies every torque by B = diag(1, 0): joint 2's column changes nothing,
    with or without joint 1's."""
    only2 = np.zeros((250, 2))
    only2[:, 1] = 3.0
    np.testing.assert_array_equal(_run(0.5, u=0.25, disturbance=only2)["final_state"][0],
                                  _run(0.5, u=0.25)["final_state"][0])
    both = only2.copy()
    both[:, 0] = 0.5
    np.testing.assert_array_equal(_run(0.5, u=0.25, disturbance=both)["final_state"][0],
                                  _run(0.5, u=0.75)["final_state"][0])


def test_rows_beyond_the_disturbance_and_zero_rows_act_as_none():
    """Steps past the last row get no torque (DFKI: past its array, nothing); a row of zeros takes
    the rig's path and gives the run without one, to the bit; per-run arrays go to their runs."""
    d = np.full((100, 2), 0.5)
    short = _run(0.4, u=0.25, trajectories=1, disturbance=d)
    full = _run(0.2, u=0.75, trajectories=1)
    np.testing.assert_array_equal(short["states"][0][:101], full["states"][0][:101])
    np.testing.assert_array_equal(_run(0.4, u=0.25, disturbance=np.zeros((200, 2)))["final_state"],
                                  _run(0.4, u=0.25)["final_state"])
    two = simulate_many_plant(np.array([X0, X0]), 0.4, plant="pendubot", controller=held(PL, (0.25,)),
                              params=P, control_rate=500.0, substeps=1,
                              disturbance=np.stack([np.zeros((200, 2)), np.full((200, 2), 0.5)]))
    np.testing.assert_array_equal(two["final_state"][0], _run(0.4, u=0.25)["final_state"][0])
    np.testing.assert_array_equal(two["final_state"][1], _run(0.4, u=0.75)["final_state"][0])


@pytest.mark.parametrize("bad", [np.zeros((10, 3)), np.zeros(10), np.full((10, 2), np.nan),
                                 np.zeros((3, 10, 2)), "x"])
def test_a_bad_disturbance_is_one_line_naming_it(bad):
    with pytest.raises(ConfigError) as err:
        _run(0.1, disturbance=bad)
    msg = str(err.value)
    assert "\n" not in msg and "disturbance" in msg, msg
