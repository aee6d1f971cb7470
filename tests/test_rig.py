"""The real rig's models in the one closed loop (dipc.rig): friction against the energy balance,
the estimator and the delay predictor against trajectories of the plant integrated by scipy,
the actuators against closed forms, the Kalman gains against the Riccati equation."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

import dipc
from _held import held
from dipc.core.registry import controller as make_controller
from dipc.errors import ConfigError
from dipc.realtime import Realtime
from dipc.rig import Rig, alpha_beta, draw_model_error
from dipc.runs import RunSettings, simulate_plant
from dipc.sim import SimConfig

P = dipc.PAPER


def _kernels(name):
    import importlib

    return importlib.import_module(dipc.plant(name).kernels)


@pytest.mark.parametrize("lam", [1e-3, 0.05, 1.0, 30.0])
def test_observer_gains_are_the_steady_state_kalman_gains(lam):
    # a position-measured double integrator with piecewise-constant white acceleration:
    # x+ = F x + G w, y = H x + v; λ = σ_a·T²/σ_m; the filter's gain K = P⁻Hᵀ(HP⁻Hᵀ + R)⁻¹
    T, sm = 1e-3, 1.0
    sa = lam * sm / T**2
    F = np.array([[1.0, T], [0.0, 1.0]])
    G = np.array([[T * T / 2], [T]])
    H = np.array([[1.0, 0.0]])
    Pm = scipy.linalg.solve_discrete_are(F.T, H.T, G @ G.T * sa**2, np.array([[sm**2]]))
    K = Pm @ H.T / (H @ Pm @ H.T + sm**2)
    alpha, beta = alpha_beta(lam)
    assert alpha == pytest.approx(K[0, 0], rel=1e-6)
    assert beta / T == pytest.approx(K[1, 0], rel=1e-6)


@pytest.mark.parametrize("name", ["dipc", "pendubot", "triple"])
def test_friction_free_step_is_the_plants_own_step(name):
    pl = dipc.plant(name)
    k = _kernels(name)
    rng = np.random.default_rng(1)
    p = k.param_tuple(pl.params.as_array())
    f = k.friction_tuple(np.zeros(pl.n_state))
    for _ in range(20):
        s = tuple(rng.uniform(-2, 2, pl.n_state))
        u = tuple(rng.uniform(-3, 3, pl.n_input))
        a = np.array(k.rk4_step(p, s, u, 1e-3))
        b = np.array(k.rk4_step_friction(p, s, u, f, 1e-3))
        assert np.allclose(a, b, rtol=0, atol=1e-13)


@pytest.mark.parametrize("name", ["dipc", "pendubot", "triple"])
def test_friction_dissipates_exactly_its_power(name):
    # no input: d(T + V)/dt = −Σ friction(q̇_i)·q̇_i, so the energy lost over a swing equals the
    # integral of the friction's power along the motion (trapezoid on a fine grid)
    pl = dipc.plant(name)
    k = _kernels(name)
    p = k.param_tuple(pl.params.as_array())
    nq = pl.n_state // 2
    fr = np.zeros(2 * nq)
    fr[0::2] = 0.02          # Coulomb at every coordinate
    fr[1::2] = 0.01          # viscous
    f = k.friction_tuple(fr)
    s = np.zeros(pl.n_state)
    s[0::2] = np.linspace(0.3, 1.1, nq)       # every coordinate off, released at rest
    s = tuple(s)
    u = (0.0,) * pl.n_input
    h, n = 1e-4, 20000
    e0 = sum(k.energy(p, s))
    power = np.empty(n + 1)

    def pw(st):
        return sum((fr[2 * c] * math.tanh(st[2 * c + 1] / dipc._physics.V_STICK)
                    + fr[2 * c + 1] * st[2 * c + 1]) * st[2 * c + 1] for c in range(nq))

    power[0] = pw(s)
    for i in range(n):
        s = k.rk4_step_friction(p, s, u, f, h)
        power[i + 1] = pw(s)
    lost = e0 - sum(k.energy(p, s))
    assert lost > 0.01
    work = h * (power.sum() - 0.5 * (power[0] + power[-1]))   # the trapezoid rule
    assert lost == pytest.approx(work, rel=2e-4)


def _free_swing(pl, s0, u, t_end, dt):
    """The plant under constant inputs, by scipy at tight tolerance, sampled every dt."""
    ts = np.arange(0.0, t_end + dt / 2, dt)
    sol = scipy.integrate.solve_ivp(lambda t, s: pl.derivative(s, u), (0, ts[-1]), s0, t_eval=ts,
                                    rtol=1e-11, atol=1e-12, method="DOP853")
    return sol.y.T


def _constant(pl, u):
    return make_controller("constant", pl, u=list(u))


@pytest.mark.parametrize("kind", ["observer", "difference"])
def test_the_estimator_converges_on_a_noise_free_run(kind):
    # the plant swings freely from a moving start; the estimator sees the exact positions, its
    # model is the plant, and it starts believing the links are at rest: the observer's
    # velocity error must die out, the differences' must stay within O(dt) of the truth
    pl = dipc.plant("dipc")
    u = (0.0, 0.0)
    s0 = np.array([0.0, 0.3, 1.0, 2.0, 0.5, -3.0])
    dt = 1e-3
    truth = _free_swing(pl, s0, u, 2.0, dt)
    rt = Realtime(_constant(pl, u), "dipc", rig=Rig(estimator=kind), control_rate=1000.0)
    err = []
    for k, s in enumerate(truth):
        rt.step_at(k * dt, s[0::2].copy())
        err.append(np.abs(rt.estimate - s))
    err = np.array(err)
    assert err[0, 1::2].max() > 1.0          # it did start wrong
    if kind == "observer":
        assert err[-200:].max() < 1e-6
    else:
        assert err[-200:, 0::2].max() == 0.0
        assert err[-200:, 1::2].max() < 0.05   # (q_k − q_{k−1})/dt lags by half a sample


@pytest.mark.parametrize(("dm", "dc"), [(0, 1), (2, 0), (2, 3)])
def test_the_predictor_gives_the_state_when_the_command_acts(dm, dc):
    # measurements dm samples old, commands acting dc samples late: the prediction made at
    # sample k is the plant's state at sample k + dc
    pl = dipc.plant("dipc")
    u = (1.5, -0.2)
    s0 = np.array([0.0, 0.0, 1.2, 0.5, 0.3, 0.0])
    dt = 1e-3
    truth = _free_swing(pl, s0, u, 1.0, dt)
    # the observer on exact positions (its model the plant) has converged after 0.3 s
    rig = Rig(estimator="observer", observer_accel_std=(1.0,), compute_delay=dc, predict=True)
    rt = Realtime(_constant(pl, u), "dipc", rig=rig, delay=dm, control_rate=1000.0)
    errs = []
    for k in range(len(truth) - dc):
        y = truth[k - dm] if k >= dm else s0
        rt.step_at(k * dt, y[0::2].copy())
        if k > 300:
            errs.append(np.abs(rt.estimate - truth[k + dc]).max())
    assert max(errs) < 1e-5     # (RK4 at 1 ms against DOP853)
    # without the prediction the estimate is of the measurement's time, dm + dc samples old
    assert np.abs(truth[300 - dm] - truth[300 + dc]).max() > 1e-3


def test_a_rig_that_changes_nothing_runs_the_ideal_loop():
    # predict with no delay and the exact estimator: the rig's path of the loop, nothing changed
    c = dipc.SwingUpController(P)
    ideal = dipc.simulate(P, c, dipc.PAPER_START, 4.0)
    rig = dipc.simulate(P, c, dipc.PAPER_START, 4.0, SimConfig(rig=Rig(predict=True)))
    assert rig.scenario["sim"]["rig"]["predict"] is True
    assert np.allclose(rig.states, ideal.states, rtol=0, atol=1e-12)
    assert np.array_equal(rig.inputs, ideal.inputs)
    assert SimConfig(rig=Rig()).rig is None and SimConfig(rig={}).rig is None


def test_compute_delay_holds_the_first_commands_back():
    # constant commands u acting dc samples late: zero input over [0, dc·dt), then u
    pl = dipc.plant("pendubot")
    u = (0.8,)
    s0 = np.array([-0.5 * math.pi + 0.2, 0.0, 0.1, 0.0])
    dc, dt = 5, 2e-3
    rs = RunSettings(control_rate=500.0, substeps=4, rig=Rig(compute_delay=dc))
    tr = simulate_plant(pl, held(pl, u), s0, 0.5, settings=rs)
    first = _free_swing(pl, s0, (0.0,), dc * dt, dt)
    rest = _free_swing(pl, first[-1], u, 0.5 - dc * dt, dt)
    truth = np.vstack([first[:-1], rest])
    assert np.abs(tr.states - truth).max() < 1e-8


def test_actuator_lag_is_a_first_order_response():
    # a step command through a lag of time constant T: the applied input 1 − exp(−t/T)
    pl = dipc.plant("pendubot")
    T = 0.02
    s0 = np.array([-0.5 * math.pi, 0.0, 0.0, 0.0])
    rs = RunSettings(control_rate=1000.0, substeps=4, rig=Rig(actuator_lag=(T,)))
    tr = simulate_plant(pl, held(pl, (1.0,)), s0, 0.3, settings=rs)
    sol = scipy.integrate.solve_ivp(lambda t, s: pl.derivative(s, (1.0 - math.exp(-t / T),)),
                                    (0, 0.3), s0, t_eval=tr.t, rtol=1e-11, atol=1e-12)
    # the lag is stepped per RK4 substep (h = T/80): within a few per cent of the input's effect
    moved = np.abs(sol.y.T - s0).max()
    assert np.abs(tr.states - sol.y.T).max() < 0.02 * moved
    # and without the lag the plant moves further, sooner
    free = simulate_plant(pl, held(pl, (1.0,)), s0, 0.3, settings=RunSettings(substeps=4))
    assert abs(free.states[50, 0] - s0[0]) > 2 * abs(tr.states[50, 0] - s0[0])


def test_an_overshooting_actuator_response_stays_within_the_input_limit():
    # k = 2 on a command held at the limit (10 N·m asked, 6 allowed): τ ← τ + 2·(6 − τ) from 0
    # alternates 12, 0, 12, …; limited to ±6 N·m as the command is (dfki's simulator clips the
    # filtered torque too, Simulator.get_real_applied_u) it reaches 6 on the first sample and
    # stays: the run is the pendubot driven by 6 N·m throughout (SciPy)
    pl = dipc.plant("pendubot")
    s0 = np.array([-0.5 * math.pi, 0.0, 0.0, 0.0])
    rs = RunSettings(control_rate=500.0, substeps=1, u_max=(6.0,), rig=Rig(actuator_response=(2.0,)))
    tr = simulate_plant(pl, held(pl, (10.0,)), s0, 0.2, settings=rs)
    sol = scipy.integrate.solve_ivp(lambda t, s: pl.derivative(s, (6.0,)), (0, 0.2), s0,
                                    t_eval=tr.t, rtol=1e-11, atol=1e-12)
    assert np.abs(sol.y.T - s0).max() > 1.0                   # it moved
    assert np.abs(tr.states - sol.y.T).max() < 1e-6


def test_fine_encoders_change_nothing_and_coarse_ones_do():
    c = dipc.SwingUpController(P)
    ideal = dipc.simulate(P, c, dipc.PAPER_START, 3.0)
    fine = dipc.simulate(P, c, dipc.PAPER_START, 3.0, SimConfig(rig=Rig(encoder_counts=(1e12, 1e12, 1e12))))
    assert np.abs(fine.states - ideal.states).max() < 1e-6
    coarse = dipc.simulate(P, c, dipc.PAPER_START, 3.0, SimConfig(rig=Rig(encoder_counts=(1e3, 64, 64))))
    assert np.abs(coarse.states - ideal.states).max() > 1e-3


def test_model_error_draws_each_physical_parameter_within_its_band():
    rng = np.random.default_rng(3)
    draws = [draw_model_error(P, 0.1, rng) for _ in range(200)]
    for k in ("m0", "m1", "m2", "l1", "l2", "d1", "d2", "I1", "I2"):
        f = np.array([getattr(d, k) for d in draws]) / getattr(P, k)
        assert f.min() >= 0.9 and f.max() <= 1.1
        assert f.max() - f.min() > 0.15       # spread over the band
    assert all(d.g == P.g and d.b0 == P.b0 for d in draws)


def test_batches_draw_the_model_error_and_noise_from_their_seed():
    starts = np.tile(np.array(dipc.PAPER_START), (6, 1))
    rig = Rig(model_error=0.2, input_noise_std=(0.5, 0.05))
    a = dipc.simulate_many(starts, 2.0, rig=rig, seed=4)
    b = dipc.simulate_many(starts, 2.0, rig=rig, seed=4)
    c = dipc.simulate_many(starts, 2.0, rig=rig, seed=5)
    assert np.array_equal(a["final_state"], b["final_state"])
    assert not np.array_equal(a["final_state"], c["final_state"])
    # same start, different plants and noise per run
    assert len({tuple(r) for r in a["final_state"].round(9)}) == 6


def test_input_noise_alone_acts_on_the_plant():
    """A rig of input noise and nothing else: the pendubot hanging at rest under a zero command
    stays exactly at rest without it (an equilibrium), and moves with it, in a single run and in
    each run of a batch; the same seed repeats the motion."""
    from dipc.runs import simulate_many_plant

    pl = dipc.plant("pendubot")
    s0 = np.array([-0.5 * math.pi, 0.0, 0.0, 0.0])
    quiet = simulate_plant(pl, held(pl, (0.0,)), s0, 0.3)
    assert np.abs(quiet.states - s0).max() < 1e-12   # cos(−π/2) is 6e-17 in floats
    rs = RunSettings(rig=Rig(input_noise_std=(0.5,)))
    noisy = simulate_plant(pl, held(pl, (0.0,)), s0, 0.3, settings=rs,
                           rng=np.random.default_rng(2))
    again = simulate_plant(pl, held(pl, (0.0,)), s0, 0.3, settings=rs,
                           rng=np.random.default_rng(2))
    assert np.abs(noisy.states - s0).max() > 1e-4
    assert np.array_equal(noisy.states, again.states)
    b = simulate_many_plant(np.tile(s0, (2, 1)), 0.3, plant="pendubot", controller=held(pl, (0.0,)),
                            rig=[Rig(), Rig(input_noise_std=(0.5,))], seed=2)
    f = np.asarray(b["final_state"])
    assert np.abs(f[0] - s0).max() < 1e-12 and np.abs(f[1] - s0).max() > 1e-4


def test_bad_rig_settings_are_one_line():
    cases = [({"estimator": "kalman"}, "estimator"), ({"encoder_counts": -1}, "encoder_counts"),
             ({"compute_delay": 1.5}, "compute_delay"), ({"model_error": 2}, "model_error"),
             ({"actuator_response": 3}, "actuator_response"),
             ({"actuator_lag": 0.01, "actuator_response": 0.5}, "actuator_response"),
             ({"observer_accel_std": 0}, "observer_accel_std"), ({"predict": "yes"}, "predict")]
    for kw, field in cases:
        with pytest.raises(ConfigError) as e:
            Rig(**kw)
        assert field in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(ConfigError, match="coulomb"):
        Rig(coulomb=(0.1, 0.2)).check_for(dipc.plant("dipc"))


def test_the_realistic_profile_is_the_issues():
    # the real-rig issue's profile, entry by entry
    from dipc.boxes import load

    box = load("realistic")
    r = box.sim_config().rig
    res = r.resolutions(dipc.plant("dipc"))
    assert res[0] == pytest.approx(1e-5) and res[1] == res[2] == pytest.approx(2 * math.pi / 4096)
    assert r.compute_delay == 1 and r.actuator_lag == (0.002,) and r.model_error == 0.1
    assert r.coulomb == (0.5, 0.01, 0.01) and r.viscous == (1.0, 0.0, 0.0)
    lim = box.limits()
    assert (lim["u1_max"], lim["u2_max"], lim["rail"]) == (30.0, 10.0, 0.3)
    assert box.sim_config().control_rate == 1000.0
    # its k3 is one the delay-safe rule accepts for the computation delay, unpredicted
    from dipc.control import check_control_rate

    check_control_rate(dipc.SwingUpConfig(**{k: v for k, v in box.batch_overrides().items()
                                             if k in ("k3",)}), 1000.0, r.compute_delay)


def test_a_changed_package_drops_the_compiled_code_of_its_subpackages_too(tmp_path, monkeypatch):
    # numba checks a cached function against its own file only: a controller kernel that reads
    # a layout constant of another module kept the old layout when that module changed (found
    # when the supervisor's configuration grew by four slots). Every __pycache__ of the package
    # is dropped on a change, not only the top one's.
    from dipc import _jit

    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    (tmp_path / "sub" / "__pycache__").mkdir(parents=True)
    (tmp_path / "__pycache__").mkdir()
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "sub" / "b.py").write_text("y = 1\n")
    stale = [tmp_path / "__pycache__" / "a.f-1.py311.nbi", tmp_path / "sub" / "__pycache__" / "b.g-2.py311.nbc"]
    for f in stale:
        f.write_text("stale")
    _, files = _jit._cache_files(tmp_path)
    assert sorted(files) == sorted(stale)


def test_a_push_on_the_compiled_loop_is_the_python_engines():
    # the Python engine is the reference loop: a push there and in the compiled loop (single
    # runs and a batch) is the same jump of the state at the same sample
    c = dipc.SwingUpController(P)
    kick = [(1.0, (0.0, 0.0, 0.0, 0.5, 0.0, -2.0))]
    py = dipc.simulate(P, c, dipc.PAPER_START, 3.0, engine="python", pushes=kick)
    cc = dipc.simulate(P, c, dipc.PAPER_START, 3.0, engine="compiled", pushes=kick)
    free = dipc.simulate(P, c, dipc.PAPER_START, 3.0, engine="compiled")
    assert np.abs(py.states - cc.states).max() < 1e-9
    assert np.abs(free.states - cc.states).max() > 0.1
    b = dipc.simulate_many(np.array([dipc.PAPER_START] * 2), 3.0, trajectories=1,
                           pushes=[kick, []])
    assert np.abs(b["states"][0][:len(cc.t)] - cc.states).max() < 1e-9
    assert np.abs(b["states"][1][:len(free.t)] - free.states).max() < 1e-9


def test_the_observer_trusts_a_noisy_sensor_less():
    # the measurement σ of the observer's gains is the encoder's rounding and the run's noise
    pl = dipc.plant("dipc")
    from dipc.rig import RC_HEAD

    rig = Rig(encoder_counts=(1e5, 4096, 4096), estimator="observer")
    quiet = rig.config(pl, 1e-3, 1, 0)
    noisy = rig.config(pl, 1e-3, 1, 0, noise_std=(1e-3, 0, 1e-3, 0, 1e-3, 0))
    alpha_q, alpha_n = quiet[RC_HEAD + 3:RC_HEAD + 6], noisy[RC_HEAD + 3:RC_HEAD + 6]
    assert np.all(alpha_n < alpha_q)
    lam = 50.0 * 1e-6 / math.hypot(2 * math.pi / 4096 / math.sqrt(12), 1e-3)
    assert alpha_n[1] == pytest.approx(alpha_beta(lam)[0])


def test_the_rig_stages_are_compiled_once_per_plant_for_every_controller():
    # the rig's estimator and actuation (their RK4s) were inlined into each (plant, controller)
    # rig loop, so every controller on a plant compiled them again: now every rig loop on a
    # plant calls the one pair of compiled stages of that plant, and a run without the rig
    # never compiles them (rendering the modules compiles nothing)
    from dipc.loop import loop_module

    def stages(plant, controller, rig, **kw):
        pl = dipc.plant(plant)
        mod = loop_module(pl.kernels, make_controller(controller, pl, **kw).compiled(), rig)
        return mod.rig_measure, mod.rig_actuate

    pendubot = stages("pendubot", "constant", True, u=[0.5])
    assert stages("pendubot", "lqr", True) == pendubot
    assert stages("pendubot", "lqr", False) == pendubot   # the ideal loop has them too, unused
    other = stages("dipc", "albahkali", True)
    assert other[0] is not pendubot[0] and other[1] is not pendubot[1]
    assert other[1].py_func.__module__ != pendubot[1].py_func.__module__


def test_the_realtime_rig_step_compiles_its_estimator_once():
    # the estimator (its model's RK4s) was inlined at two sites of the real-time rig step, the
    # coasting over refused samples and the step itself, so numba compiled it twice into the
    # module, and twice more when a tuple measurement came: now one site (``_coast``, which
    # estimates the sample after coasting) takes no measurement argument, so it is compiled
    # once whatever form the measurement takes, and the step itself holds no estimator
    import sys

    pl = dipc.plant("dipc")
    rt = Realtime(_constant(pl, (0.0, 0.0)), "dipc", rig=Rig(estimator="observer"),
                  control_rate=1000.0)
    mod = sys.modules[rt._rt_step.py_func.__module__]
    y = (0.0, math.pi / 2, 0.0)
    assert rt.step_at(0.0, np.array(y))[-1] != -2
    assert rt.step_at(0.001, np.array((0.0, math.pi / 2 + 3.0, 0.0)))[-1] == -2   # a jump
    assert rt.step_at(0.002, y)[-1] != -2     # a tuple; coasts over the refused sample
    assert len(mod.rt_step_rig.signatures) == 2       # the array and the tuple form
    # compiled once when the step is compiled here; not at all when numba's cache served the
    # step (the estimator is then inside the cached code): at most once either way
    assert len(mod._coast.signatures) <= 1
    assert "estimate" in mod._coast.py_func.__code__.co_names
    assert "estimate" not in mod.rt_step_rig.py_func.__code__.co_names
