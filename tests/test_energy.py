"""Energy: conservation of the passive plant, the power of the inputs, (11), (17) and (19).

Truth: conservation of mechanical energy (frictionless plant), the work of the generalized
forces U = [u1, u2, 0] (power u1·ẋ + u2·θ̇1; for inputs held over a step the work is exactly
u1·Δx + u2·Δθ1), the analytic d/dt of the symbolic energies, RK4's fourth order, a continuous
integration of ∫F·l1·θ̇1 dt alongside the state, and a simulated stiff brake of link 1.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate

import _sympy_model as sm
import dipc
from dipc import control, model
from dipc.control import BrakeController

P = dipc.PAPER
START = np.array(dipc.PAPER_START)


def _passive_drift(rate, substeps, duration=10.0):
    cfg = dipc.SimConfig(control_rate=rate, substeps=substeps)
    tr = dipc.simulate(P, control.ConstantInput(0.0, 0.0), START, duration, cfg)
    assert tr.stop_reason == "duration" and len(tr) == int(round(duration * rate)) + 1
    e = np.array([sm.total_energy(P, s) for s in tr.states[::10]])
    return float(np.max(np.abs(e - e[0])) / abs(e[0]))


def test_passive_motion_conserves_energy_10s():
    """1 kHz × 4 RK4 substeps (h = 0.25 ms) keeps |ΔE|/E below 1e-8 for 10 s
    of the chaotic free motion from (34); h = 0.5 ms is the largest step that does
    (1 kHz × 1 substep drifts ≈ 2e-8)."""
    assert _passive_drift(1000.0, 4) < 1e-8      # measured ≈ 9e-11
    assert _passive_drift(1000.0, 2) < 1e-8      # measured ≈ 1.3e-9


def test_rk4_energy_error_is_fourth_order():
    """Halving the step divides the energy error by ≈ 2⁴ (RK4), over 2 s of free motion."""
    e1 = _passive_drift(1000.0, 1, 2.0)
    e2 = _passive_drift(1000.0, 2, 2.0)
    e4 = _passive_drift(1000.0, 4, 2.0)
    assert e1 > e2 > e4
    for big, small in ((e1, e2), (e2, e4)):
        assert 8.0 < big / small < 32.0, (e1, e2, e4)


def test_energy_rate_equals_input_power_on_random_states():
    """d/dt E_total (analytic gradient of the symbolic energy · dipc's state derivative)
    = u1·ẋ + u2·θ̇1, for random states, inputs and parameter sets."""
    rng = np.random.default_rng(21)
    for i in range(200):
        params = P if i % 2 else dipc.Params(**vars(sm.random_params(rng)))
        s = sm.random_state(rng)
        u = (rng.uniform(-30, 30), rng.uniform(-8, 8))
        ds = model.state_derivative(params, s, u)
        rate = sm.total_energy_rate(params, s, (ds[1], ds[3], ds[5]))
        power = u[0] * s[1] + u[1] * s[3]
        scale = max(1.0, abs(power), float(np.max(np.abs(ds))))
        assert abs(rate - power) <= 1e-10 * scale, (s, u, rate, power)


class _SmoothOpenLoop:
    mode_names = ("open_loop",)
    mode_code = 0

    def reset(self):
        pass

    def __call__(self, t, measured):
        return 1.5 * math.sin(3.0 * t) + 0.3, 0.08 * math.cos(5.0 * t)


def test_work_of_held_inputs_equals_energy_change():
    """With the inputs held over each sample, E(t_{k+1}) − E(t_k) = u1·Δx + u2·Δθ1 exactly
    (work of constant generalized forces): for a constant and for a smooth open-loop input."""
    for ctrl in (control.ConstantInput(0.7, -0.05), _SmoothOpenLoop()):
        tr = dipc.simulate(P, ctrl, START, 3.0, dipc.SimConfig(substeps=4))   # h = 0.25 ms
        assert tr.stop_reason == "duration"
        e = model.total_energy(P, tr.states)
        dx = np.diff(tr.states[:, 0])
        dth1 = np.diff(tr.states[:, 2])
        work = tr.inputs[:-1, 0] * dx + tr.inputs[:-1, 1] * dth1
        step_err = np.max(np.abs(np.diff(e) - work))      # RK4 local error only
        total_err = abs((e[-1] - e[0]) - np.sum(work))
        assert step_err < 2e-10, step_err                 # measured ≤ 1.4e-11
        assert total_err < 1e-9, total_err                # measured ≤ 3e-11
        assert abs(e[-1] - e[0]) > 0.05      # the inputs did change the energy noticeably


# ---- (17) and (19) against a simulated near-instant stop ---------------------------------


def _brake_run(s0, k3):
    """Brake link 1 with θ̈1 = −k3·θ̇1 sampled at 20·k3 Hz for 40/k3 s (θ̇1 → e⁻⁴⁰·θ̇1⁻)."""
    cfg = dipc.SimConfig(control_rate=20.0 * k3, substeps=1)
    return dipc.simulate(P, BrakeController(P, k3=k3), s0, 40.0 / k3, cfg)


def _jump_at_impulse(tr, k3):
    """θ̇2 just after the stop: the smooth motion after the brake (t ≥ 20/k3) extrapolated
    back to the centroid 1/k3 of the exponential braking impulse."""
    sel = tr.t >= 20.0 / k3
    return float(np.polyval(np.polyfit(tr.t[sel], tr.states[sel, 5], 2), 1.0 / k3))


BRAKE_CASES = [np.array([0.0, 0.0, math.pi / 2 + 0.1, 2.0, -0.8, 1.5]),
               np.array([0.0, 0.0, math.pi / 2 - 0.15, -3.0, 2.2, -0.4]),
               np.array([0.0, 0.0, 1.45, 1.2, -2.0 * math.pi / 3, 0.0])]


def test_stiff_brake_matches_stop_loss_19_and_velocity_jump_17():
    """A stiff sampled Case II brake (k3 = 1e5) with the cart held from ẋ = 0: the simulated
    E2 loss is (19) to 1e-4 J (measured ≤ 3.5e-6 J) and θ̇2 just after is (17) to 1e-3 rad/s
    (measured ≤ 2.5e-4 rad/s)."""
    k3 = 1e5
    for s0 in BRAKE_CASES:
        tr = _brake_run(s0, k3)
        end = tr.states[-1]
        assert abs(end[3]) < 1e-9 * abs(s0[3])                 # link 1 stopped
        assert np.max(np.abs(tr.states[:, 1])) < 1e-6           # cart held (ẋ ≈ 1e-8)
        d_e2 = sm.link2_energy(P, end) - sm.link2_energy(P, s0)
        want_loss = model.stop_loss(P, s0[4], s0[3])
        assert want_loss < -5e-3
        assert abs(d_e2 - want_loss) < 1e-4, (d_e2, want_loss)
        want_jump = model.velocity_jump(P, s0[4], s0[3], s0[5])
        assert abs(want_jump - s0[5]) > 0.4                     # a real jump
        assert abs(_jump_at_impulse(tr, k3) - want_jump) < 1e-3


def test_brake_converges_to_the_impulsive_limit():
    """Ten times stiffer brake, ten times closer to (17): the residual is the finite duration."""
    s0 = BRAKE_CASES[0]
    want = model.velocity_jump(P, s0[4], s0[3], s0[5])
    err5 = abs(_jump_at_impulse(_brake_run(s0, 1e5), 1e5) - want)
    err6 = abs(_jump_at_impulse(_brake_run(s0, 1e6), 1e6) - want)
    assert err6 < 0.2 * err5, (err5, err6)


def test_slow_brake_is_not_impulsive():
    """The same check with a gentle brake (k3 = 20) does NOT match (19): the test above
    could not pass for any brake; it passes because the stop is near-instant."""
    s0 = np.array([0.0, 0.0, math.pi / 2 + 0.1, 2.0, -0.8, 1.5])
    tr = dipc.simulate(P, BrakeController(P, k3=20.0), s0, 0.6, dipc.SimConfig(control_rate=1000.0))
    d_e2 = sm.link2_energy(P, tr.states[-1]) - sm.link2_energy(P, s0)
    assert abs(d_e2 - model.stop_loss(P, s0[4], s0[3])) > 1e-3


# ---- (11) along trajectories with the cart held ------------------------------------------

def _case1_rhs(k1, k2):
    def rhs(_t, y):
        s = y[:6]
        u = control.case1_inputs(P, s, k1, k2)
        ds = model.state_derivative(P, s, u)
        F = model.interaction_force(P, s, accelerations=(ds[1], ds[3], ds[5]))
        return np.concatenate([ds, [F * P.l1 * s[3]]])
    return rhs


def test_eq11_work_of_F_equals_E2_change_continuous_case1():
    """Case I applied continuously from rest with ẋ = 0: E2(t) − E2(0) = ∫F·l1·θ̇1 dt (11),
    and (ERRATA 7) = ½·(1 + k1)·m2·l1²·θ̇1(t)² at every instant."""
    k1 = 1.0
    s0 = np.array([0.0, 0.0, math.pi / 2 - 0.1, 0.0, 0.6, 1.0])
    sol = scipy.integrate.solve_ivp(_case1_rhs(k1, 1.0), (0.0, 0.25), np.append(s0, 0.0),
                                    method="DOP853", rtol=1e-11, atol=1e-12, dense_output=True)
    assert sol.success
    e20 = sm.link2_energy(P, s0)
    moved = 0.0
    for t in np.linspace(0.0, 0.25, 51):
        y = sol.sol(t)
        s, work = y[:6], y[6]
        assert abs(s[1]) < 1e-12                                     # cart held
        d_e2 = sm.link2_energy(P, s) - e20
        assert abs(d_e2 - work) < 1e-9, (t, d_e2, work)
        assert abs(d_e2 - 0.5 * (1 + k1) * P.m2 * P.l1 ** 2 * s[3] ** 2) < 1e-9
        moved = max(moved, abs(s[3]))
    assert moved > 0.5                                               # link 1 really moved


def test_eq11_along_simulated_sampled_case1():
    """dipc.simulate of Case I at 10 kHz from ẋ = 0: E2 changes by ∫(F·l1·θ̇1 + ẋ·F_X) dt, the
    integral taken per hold interval by the trapezoidal rule with the held input (O(dt³) per
    step). Between samples the held u1 lets ẋ drift to ~1e-5 m/s, so the ẋ·F_X term (ERRATA 8,
    F_X by Newton–Euler) is kept; without it the balance is off by ~1.7e-6 J."""
    class Case1:
        mode_names = ("drive",)
        mode_code = 0

        def reset(self):
            pass

        def __call__(self, t, s):
            return control.case1_inputs(P, s, 1.0, 1.0)

    rate = 10000.0
    s0 = np.array([0.0, 0.0, math.pi / 2 + 0.12, 0.0, -0.9, -1.2])
    tr = dipc.simulate(P, Case1(), s0, 0.25, dipc.SimConfig(control_rate=rate, substeps=2))
    assert np.max(np.abs(tr.states[:, 1])) < 1e-4                       # ẋ ≈ 0 throughout
    power = []
    for i in range(len(tr) - 1):
        u = tr.inputs[i]
        ends = []
        for s in (tr.states[i], tr.states[i + 1]):
            acc = model.forward_dynamics(P, s, u)
            F = model.interaction_force(P, s, accelerations=acc)
            ends.append(F * P.l1 * s[3] + s[1] * sm.joint_force_inertial(P, s, acc)[0])
        power.append(0.5 * (ends[0] + ends[1]) / rate)
    work = np.concatenate([[0.0], np.cumsum(power)])
    d_e2 = model.link2_energy(P, tr.states) - model.link2_energy(P, s0)
    assert np.max(np.abs(d_e2)) > 0.02
    assert np.max(np.abs(d_e2 - work)) < 1e-7, np.max(np.abs(d_e2 - work))   # measured 1.1e-9


def test_energy_spent_is_the_work_of_the_inputs():
    """metrics.energy_spent = Σ|u1·Δx| + |u2·Δθ1|: a constant push on the cart from the hanging
    rest does only positive work while the cart keeps speeding up, so it equals the energy gained
    (work–energy theorem); in general it bounds |ΔE| from above, and simulate_many accumulates
    the same sum in its loop."""
    from dipc import metrics

    down = [0.0, 0.0, -math.pi / 2, 0.0, -math.pi / 2, 0.0]
    tr = dipc.simulate(P, control.ConstantInput(4.0, 0.0), down, 0.3, dipc.SimConfig(substeps=4))
    assert np.all(np.diff(tr.states[:, 0]) > 0)              # the cart only moves forward
    e = model.total_energy(P, tr.states)
    spent = metrics.energy_spent(tr)
    assert spent > 0.05
    assert spent == pytest.approx(e[-1] - e[0], rel=1e-9)
    # the swing-up: braking costs too, so the actuators spend more than the plant gains
    sw = dipc.simulate(P, dipc.SwingUpController(P), START, 3.0)
    es = model.total_energy(P, sw.states)
    spent = metrics.energy_spent(sw)
    assert spent > abs(es[-1] - es[0]) + 0.1
    assert metrics.summary(sw, P)["energy_spent"] == spent
    batch = dipc.simulate_many(np.array([START]), 3.0)
    assert batch["energy_spent"][0] == pytest.approx(spent, rel=1e-12)
    thinned = dipc.simulate(P, dipc.SwingUpController(P), START, 0.1,
                            dipc.SimConfig(record_every=10))
    with pytest.raises(dipc.ConfigError, match="record_every"):
        metrics.energy_spent(thinned)
    assert math.isnan(metrics.summary(thinned, P)["energy_spent"])
