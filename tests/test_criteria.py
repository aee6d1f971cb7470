"""The per-run criteria and the score (dipc.criteria) against closed forms of known records and
against the plant's energy (a conservation law) on a run of the compiled loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

import dipc
from dipc import criteria as C
from dipc.trajectory import Trajectory

DT = 1e-3
PLANT = dipc.plant("dipc")


def record(t, states, inputs, stop="duration"):
    return Trajectory(t=np.asarray(t, float), states=np.asarray(states, float),
                      inputs=np.asarray(inputs, float), modes=np.zeros(len(t), dtype=np.int64),
                      mode_names=("open_loop",), scenario={"plant": "dipc"}, stop_reason=stop)


def upright(n):
    s = np.zeros((n, 6))
    s[:, 2] = math.pi / 2
    return s


def test_constant_input_record_against_closed_forms():
    # x = a t²/2, θ1 = π/2 + b t²/2 under constant inputs (U1, U2), sampled every DT over T
    a, b, u1, u2, n = 0.4, -0.3, 2.0, -0.5, 3001
    t = np.arange(n) * DT
    T = t[-1]
    s = upright(n)
    s[:, 0], s[:, 1] = a * t ** 2 / 2, a * t
    s[:, 2], s[:, 3] = math.pi / 2 + b * t ** 2 / 2, b * t
    traj = record(t, s, np.tile([u1, u2], (n, 1)))
    c = C.evaluate(traj)
    # monotone coordinates: Σ|u·Δq| telescopes to |u|·|q(T) − q(0)|
    assert c["energy"] == pytest.approx(abs(u1) * a * T ** 2 / 2 + abs(u2) * abs(b) * T ** 2 / 2, rel=1e-12)
    assert c["integrated_abs_u_u1"] == pytest.approx(abs(u1) * T, rel=1e-12)
    assert c["integrated_abs_u_u2"] == pytest.approx(abs(u2) * T, rel=1e-12)
    assert c["input_cost"] == pytest.approx((u1 ** 2 + u2 ** 2) * T, rel=1e-12)
    assert c["max_abs_u_u1"] == abs(u1) and c["max_abs_u_u2"] == abs(u2)
    assert c["smoothness_u1"] == 0.0 and c["smoothness_u2"] == 0.0
    # left rectangle rule of ∫ (a²+b²) t² dt: Σ_{i<n−1} (iΔt)²Δt = Δt³ (n−2)(n−1)(2n−3)/6 …
    m = n - 1
    exact_sum = (a ** 2 + b ** 2) * DT ** 3 * (m - 1) * m * (2 * m - 1) / 6
    assert c["velocity_cost"] == pytest.approx(exact_sum, rel=1e-12)
    # … which tends to (a²+b²) T³/3
    assert c["velocity_cost"] == pytest.approx((a ** 2 + b ** 2) * T ** 3 / 3, rel=2e-3)
    assert c["max_cart_travel"] == pytest.approx(a * T ** 2 / 2, rel=1e-12)
    assert c["max_th1_dev"] == pytest.approx(abs(b) * T ** 2 / 2, rel=1e-12)


def test_sinusoidal_input_against_closed_forms():
    A, f, periods = 3.0, 2.0, 4
    n = int(round(periods / f / DT)) + 1
    t = np.arange(n) * DT
    T = t[-1]
    u = np.column_stack([A * np.sin(2 * math.pi * f * t), np.zeros(n)])
    c = C.evaluate(record(t, upright(n), u))
    # Σ|A sin(πi/N)|·Δt over a half period of N samples is A·Δt·cot(π/2N) (→ 2AT/π per period)
    N = int(round(0.5 / f / DT))
    assert c["integrated_abs_u_u1"] == pytest.approx(2 * periods * A * DT / math.tan(math.pi / (2 * N)), rel=1e-10)
    assert c["integrated_abs_u_u1"] == pytest.approx(2 * A * T / math.pi, rel=1e-4)
    assert c["input_cost"] == pytest.approx(A ** 2 * T / 2, rel=1e-6)
    # Δu = 2A sin(ωΔt/2) cos(ω(t + Δt/2)): over whole periods its std is √2·A·sin(ωΔt/2)
    w = 2 * math.pi * f
    assert c["smoothness_u1"] == pytest.approx(math.sqrt(2) * A * math.sin(w * DT / 2), rel=1e-3)
    assert c["max_abs_u_u1"] == pytest.approx(A, rel=1e-4)
    assert c["energy"] == 0.0            # the actuated coordinates never move
    assert c["velocity_cost"] == 0.0


def test_swingup_time_is_the_last_entry_into_the_region_angles_wrapped():
    n = 6001
    t = np.arange(n) * DT
    s = upright(n)
    # link 2 one turn away (2π: the upright, wrapped) and in the region from 1 s to 1.5 s, out
    # again until 2 s, then a decay 0.5·e^{−(t−2)}: inside once 0.5·e^{−(t−2)} ≤ 0.01 (the
    # rate −0.5·e^{−(t−2)} is inside before that), at t* = 2 + ln 50
    e = np.where(t < 1.0, 1.0, 0.0)
    e = np.where((t >= 1.5) & (t < 2.0), 0.3, e)
    late = t >= 2.0
    e[late] = 0.5 * np.exp(-(t[late] - 2.0))
    s[:, 4] = 2 * math.pi + e
    s[late, 5] = -0.5 * np.exp(-(t[late] - 2.0))
    traj = record(t, s, np.zeros((n, 2)))
    assert C.success(traj)
    t_star = 2.0 + math.log(50.0)
    assert C.swingup_time(traj) == pytest.approx(t_star, abs=1.5 * DT)
    # a run that ends outside the region, or stopped at a limit, failed: no swing-up time
    s2 = s.copy()
    s2[-1, 0] = 0.02
    assert not C.success(record(t, s2, np.zeros((n, 2))))
    assert math.isnan(C.swingup_time(record(t, s2, np.zeros((n, 2)))))
    assert not C.success(record(t, s, np.zeros((n, 2)), stop="rail_limit"))


def test_region_uses_the_plants_tolerances():
    tol = np.array(PLANT.state.tol)
    target = np.array(PLANT.state.target)
    for j in range(6):
        inside, outside = target.copy(), target.copy()
        inside[j] += 0.99 * tol[j]
        outside[j] += 1.01 * tol[j]
        assert C.in_region(inside, PLANT.state) and not C.in_region(outside, PLANT.state)


def test_score_formula_and_normalizations():
    norms = C.normalizations()
    zero = {"success": 1.0, "swingup_time": 0.0, "energy": 0.0, "input_cost": 0.0,
            "velocity_cost": 0.0, "smoothness_u1": 0.0, "smoothness_u2": 0.0}
    assert C.score(zero) == 1.0
    assert C.score({**zero, "success": 0.0}) == 0.0
    # every cᵢ at nᵢ·atanh(1/2)/π: each tanh is 1/2, the score 1 − 5·(1/2)/5 = 1/2
    k = math.atanh(0.5) / math.pi
    half = {"success": 1.0, "swingup_time": k * norms["swingup_time"], "energy": k * norms["energy"],
            "input_cost": k * norms["input_cost"], "velocity_cost": k * norms["velocity_cost"],
            "smoothness_u1": 0.6 * k * norms["smoothness"], "smoothness_u2": 0.8 * k * norms["smoothness"]}
    assert C.score(half) == pytest.approx(0.5, rel=1e-12)
    # the energy normalization is ten times the potential energy from hanging to upright,
    # which the plant's own energy kernel gives
    up = PLANT.energy(PLANT.state.target)[1]
    down = PLANT.energy((0.0, 0.0, -math.pi / 2, 0.0, 0.0, 0.0))[1]
    assert norms["energy"] == pytest.approx(10 * (up - down), rel=1e-12)
    # the velocity normalization's rate: link 2 with that rate at the bottom (link 1 upright,
    # fixed) has the kinetic energy to rise to upright: ½·(I2 + m2 d2²)·ω² = 2·m2·g·d2
    p = dipc.PAPER
    w2 = norms["velocity_cost"] / norms["swingup_time"]
    assert 0.5 * (p.I2 + p.m2 * p.d2 ** 2) * w2 == pytest.approx(2 * p.m2 * p.g * p.d2, rel=1e-12)


def test_energy_equals_the_work_done_on_the_plant():
    """Constant cart force from hanging (no friction in the paper's model): the actuators' work
    Σ u·Δx equals the change of the plant's mechanical energy; the cart only moves forwards,
    so Σ|u·Δx| is that work."""
    assert dipc.PAPER.b0 == 0.0
    traj = dipc.simulate_plant("dipc", "constant", (0.0, 0.0, -math.pi / 2, 0.1, 0.2, 0.0), 2.0,
                               controller_settings_={"u": [0.8, 0.0]},
                               settings=dipc.RunSettings(substeps=4))
    assert np.all(np.diff(traj.states[:, 0]) >= 0)
    e0, e1 = (sum(PLANT.energy(traj.states[i])) for i in (0, -1))
    assert C.energy(traj) == pytest.approx(e1 - e0, rel=1e-7)
    assert C.energy(traj) == pytest.approx(0.8 * (traj.states[-1, 0] - traj.states[0, 0]), rel=1e-12)


def test_step_time_is_measured_and_positive():
    traj = dipc.simulate_plant("dipc", "constant", (0.0, 0.0, -math.pi / 2, 0.0, 0.0, 0.0), 0.2)
    st = C.step_time(dipc.controller("lqr", "dipc"), traj, repeat=1)
    assert st["gross"] > 0 and st["overhead"] > 0 and st["net"] >= 0
    assert st["gross"] < 1e-3   # a compiled step: far below a control period


def test_held_is_the_last_catch_lasting_to_the_end():
    # modes: approach, balance (caught), approach (lost), balance from t = 0.5 s to the end
    t = np.arange(0.0, 1.0, 0.1)
    names = ("approach", "balance")
    modes = np.array([0, 0, 1, 1, 0, 1, 1, 1, 1, 1])
    far = np.tile([0.5, 0.0, 0.5, 0.0, 2.0, 0.0], (len(t), 1))      # never in the region
    tr = Trajectory(t=t, states=far, inputs=np.zeros((len(t), 2)), modes=modes,
                    mode_names=names, stop_reason="duration")
    assert C.held(tr) and C.held_time(tr) == pytest.approx(0.5)
    assert not C.success(tr)
    crit = C.evaluate(tr, dipc.plant("dipc"), success_test="held")
    assert crit["success"] == 1.0 and crit["swingup_time"] == pytest.approx(0.5)
    assert C.evaluate(tr, dipc.plant("dipc"))["success"] == 0.0
    # a run that stopped early, or that ends outside the catch, is not held
    early = Trajectory(t=t, states=far, inputs=np.zeros((len(t), 2)), modes=modes,
                       mode_names=names, stop_reason="rail_limit")
    lost = Trajectory(t=t, states=far, inputs=np.zeros((len(t), 2)), modes=np.r_[modes[:-1], 0],
                      mode_names=names, stop_reason="duration")
    assert not C.held(early) and not C.held(lost) and math.isnan(C.held_time(lost))
