"""The sampled-data simulator: RK4 against solve_ivp, saturation, limits, noise, delay, events,
and the two engines.

Truth: an independent integrator (scipy's DOP853 at tight tolerance, via dipc.simulate_ivp
and directly on one hold interval), the recorded measurement of a tiny recording controller
(what the controller really saw), and the symbolic E2 of tests/_sympy_model.py.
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
NEAR_UP = np.array([0.02, 0.0, math.pi / 2 + 0.03, 0.0, -0.05, 0.1])


class Recorder:
    """Records (t, measured state) at every call; returns the inputs of an inner law."""

    mode_names = ("rec",)
    mode_code = 0

    def __init__(self, inner=None):
        self.inner = inner
        self.seen_t, self.seen = [], []

    def reset(self):
        self.seen_t, self.seen = [], []

    def __call__(self, t, measured):
        self.seen_t.append(t)
        self.seen.append(np.array(measured, dtype=float))
        return (0.0, 0.0) if self.inner is None else self.inner(t, measured)



def _replay_interval(s, u, dt):
    """One hold interval by solve_ivp on the symbolic plant (independent of dipc's RK4)."""
    def rhs(_t, y):
        return sm.state_derivative(P, y, u)
    sol = scipy.integrate.solve_ivp(rhs, (0.0, dt), s, method="DOP853", rtol=1e-12, atol=1e-13)
    return sol.y[:, -1]


# ---- RK4 against solve_ivp -----------------------------------------------------------------

def _max_angle_diff(a, b):
    assert len(a) == len(b)
    return float(np.max(np.abs(a.states[:, [2, 4]] - b.states[:, [2, 4]])))


def test_rk4_matches_solve_ivp_swingup():
    """The full supervisor from (34) for 3 s (pump, coast, balance): RK4 at 1 kHz and DOP853
    at rtol = atol = 1e-12 agree to 1e-5 with the default one step per sample (h = 1 ms,
    measured ≈ 2e-6) and to 5e-8 with 4 (measured ≈ 7e-9), the ×16 per halving of a
    fourth-order method. The supervisor is discontinuous, but every switch falls on the same
    sample in all runs (checked: equal mode arrays), so the whole run can be compared."""
    b = dipc.simulate_ivp(P, dipc.SwingUpController(P), START, 3.0)
    errs = {}
    for sub, tol in ((None, 1e-5), (4, 5e-8)):
        a = dipc.simulate(P, dipc.SwingUpController(P), START, 3.0, dipc.SimConfig(substeps=sub))
        assert np.array_equal(a.modes, b.modes)
        assert {"drive_ccw", "drive_cw", "brake", "coast", "balance"} <= {
            a.mode_names[m] for m in a.modes}
        errs[sub] = float(np.max(np.abs(a.states - b.states)))
        assert errs[sub] < tol, (sub, errs[sub])
        assert np.allclose(a.inputs, b.inputs, rtol=1e-6, atol=5e-4 if sub is None else 1e-5)
    assert 30.0 < errs[None] / errs[4] < 1000.0, errs      # 4⁴ = 256 for a fourth-order method


def test_rk4_matches_solve_ivp_passive_and_lqr():
    passive = [dipc.simulate(P, control.ConstantInput(0.0, 0.0), START, 3.0),
               dipc.simulate_ivp(P, control.ConstantInput(0.0, 0.0), START, 3.0)]
    assert _max_angle_diff(*passive) < 1e-6                 # measured ≈ 1e-9 rad
    lqr = [dipc.simulate(P, dipc.LQRController(P), NEAR_UP, 3.0),
           dipc.simulate_ivp(P, dipc.LQRController(P), NEAR_UP, 3.0)]
    assert _max_angle_diff(*lqr) < 1e-6
    assert np.max(np.abs(lqr[0].states[-1] - model.UPRIGHT)) < 1e-3   # and it did balance


def test_recorded_step_is_the_plant_under_the_recorded_input():
    """states[i+1] is states[i] advanced by dt under inputs[i] (independent integrator)."""
    cfg = dipc.SimConfig(u1_max=4.0, u2_max=1.0)
    tr = dipc.simulate(P, dipc.SwingUpController(P), START, 1.5, cfg)
    sat = np.nonzero((np.abs(tr.inputs[:-1, 0]) == 4.0) | (np.abs(tr.inputs[:-1, 1]) == 1.0))[0]
    idx = list(sat[:: max(1, len(sat) // 5)][:5]) + [0, len(tr) // 2, len(tr) - 2]
    assert len(sat) > 0
    for i in idx:
        want = _replay_interval(tr.states[i], tr.inputs[i], cfg.dt)
        assert np.allclose(tr.states[i + 1], want, rtol=1e-9, atol=1e-9), i


# ---- saturation and limits -----------------------------------------------------------------

@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_saturation_respected(engine):
    cfg = dipc.SimConfig(u1_max=4.0, u2_max=1.0)
    tr = dipc.simulate(P, dipc.SwingUpController(P), START, 2.0, cfg, engine=engine)
    u = tr.inputs[np.all(np.isfinite(tr.inputs), axis=1)]
    assert np.all(np.abs(u[:, 0]) <= 4.0) and np.all(np.abs(u[:, 1]) <= 1.0)
    # the limits were reached (the check is not vacuous: unsaturated, the law asks for more)
    assert np.max(np.abs(u[:, 0])) == 4.0 and np.max(np.abs(u[:, 1])) == 1.0
    free = dipc.simulate(P, dipc.SwingUpController(P), START, 2.0, engine=engine)
    assert np.max(np.abs(free.inputs[:, 0])) > 4.0 and np.max(np.abs(free.inputs[:, 1])) > 1.0


def _assert_stopped(tr, reason, duration):
    assert tr.stop_reason == reason
    stops = tr.events_named("stop")
    assert len(stops) == 1 and stops[0].data["reason"] == reason
    assert stops[0].time == pytest.approx(tr.t[-1])
    assert tr.t[-1] < duration
    assert np.all(np.isnan(tr.inputs[-1]))                      # nothing applied after the stop
    assert np.all(np.isfinite(tr.states[:-1])) and np.all(np.isfinite(tr.inputs[:-1]))
    assert len(tr.t) == len(tr.states) == len(tr.inputs) == len(tr.modes)


def test_rail_limit_stops_the_run():
    rail = 0.05
    tr = dipc.simulate(P, control.ConstantInput(3.0, 0.0), START, 2.0, dipc.SimConfig(rail=rail))
    _assert_stopped(tr, "rail_limit", 2.0)
    assert abs(tr.states[-1, 0]) > rail
    assert np.all(np.abs(tr.states[:-1, 0]) <= rail)


def test_joint1_limit_stops_the_run():
    lim = (1.0, 2.0)
    tr = dipc.simulate(P, control.ConstantInput(0.0, 0.0), START, 5.0,
                       dipc.SimConfig(th1_limits=lim))
    _assert_stopped(tr, "joint1_limit", 5.0)
    assert not lim[0] <= tr.states[-1, 2] <= lim[1]
    assert np.all((tr.states[:-1, 2] >= lim[0]) & (tr.states[:-1, 2] <= lim[1]))


@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_limits_in_both_engines(engine):
    """The supervisor's own motion of link 1 (within π/2 ± 0.2) hits tight joint limits."""
    lim = (math.pi / 2 - 0.15, math.pi / 2 + 0.15)      # the start (34) is inside: −0.12
    tr = dipc.simulate(P, dipc.SwingUpController(P), START, 3.0, dipc.SimConfig(th1_limits=lim),
                       engine=engine)
    _assert_stopped(tr, "joint1_limit", 3.0)
    assert not lim[0] <= tr.states[-1, 2] <= lim[1]
    assert len(tr) > 100                                   # mid-run (measured: t = 0.249 s)
    assert np.all((tr.states[:-1, 2] >= lim[0]) & (tr.states[:-1, 2] <= lim[1]))


def test_diverging_state_stops_non_finite():
    """A sampled brake with k3/f = 5 (> 2) diverges geometrically until the state or the
    inputs computed from it overflow: the run stops with 'non_finite' at the first non-finite
    sample (state or input), and no non-finite row before it."""
    s0 = [0.0, 0.0, math.pi / 2, 0.5, 0.3, 0.0]
    tr = dipc.simulate(P, BrakeController(P, k3=5000.0), s0, 2.0)
    _assert_stopped(tr, "non_finite", 2.0)
    last = np.concatenate([tr.states[-1], tr.inputs[-1]])
    assert not np.all(np.isfinite(last))
    assert np.all(np.isfinite(tr.states[:-1])) and np.all(np.isfinite(tr.inputs[:-1]))
    assert len(tr) < 100                                   # stopped early, not after 2000 rows
    assert np.max(np.abs(tr.states[:-1, 3])) > 1e3         # it did diverge before overflowing
    ok = dipc.simulate(P, BrakeController(P, k3=1000.0), s0, 0.5)          # k3/f = 1: fine
    assert ok.stop_reason == "duration" and abs(ok.states[-1, 3]) < 1e-3


def test_non_finite_controller_output_stops_the_run():
    class Nan:
        mode_names = ("x",)
        mode_code = 0

        def reset(self):
            pass

        def __call__(self, t, s):
            return (math.nan, 0.0) if t >= 0.05 - 1e-12 else (0.0, 0.0)

    tr = dipc.simulate(P, Nan(), START, 1.0)
    assert tr.stop_reason == "non_finite"
    assert tr.events_named("stop")[0].data["reason"] == "non_finite"
    assert tr.t[-1] == pytest.approx(0.05)
    assert np.all(np.isfinite(tr.states))                  # the state itself never went bad


# ---- noise and delay -------------------------------------------------------------------------

STD = (1e-3, 2e-3, 3e-3, 4e-3, 5e-3, 6e-3)


def _noisy_run(seed, inner=None, delay=0, duration=2.0, s0=START):
    rec = Recorder(inner)
    cfg = dipc.SimConfig(noise_std=STD, delay=delay)
    tr = dipc.simulate(P, rec, s0, duration, cfg, rng=np.random.default_rng(seed))
    return tr, np.array(rec.seen)


def test_measurement_noise_reproducible_and_seeded():
    tr1, seen1 = _noisy_run(7)
    tr2, seen2 = _noisy_run(7)
    tr3, seen3 = _noisy_run(8)
    assert np.array_equal(seen1, seen2) and np.array_equal(tr1.states, tr2.states)
    noise1 = seen1 - tr1.states
    noise3 = seen3 - tr3.states
    assert not np.allclose(noise1, noise3)
    # the noise is what was asked for: zero mean, the given std per state, independent seeds
    assert np.allclose(noise1.std(axis=0), STD, rtol=0.1)
    assert np.all(np.abs(noise1.mean(axis=0)) < 4 * np.array(STD) / math.sqrt(len(noise1)) + 1e-12)
    assert abs(np.corrcoef(noise1[:, 2], noise3[:, 2])[0, 1]) < 0.1
    # recorded states are the true plant (passive here: identical with or without noise)
    clean = dipc.simulate(P, control.ConstantInput(0.0, 0.0), START, 2.0)
    assert np.array_equal(tr1.states, clean.states)


def test_noise_reaches_the_closed_loop():
    lqr = dipc.LQRController(P)
    tr_a, _ = _noisy_run(1, lqr, s0=NEAR_UP)
    tr_b, _ = _noisy_run(1, lqr, s0=NEAR_UP)
    tr_c, _ = _noisy_run(2, lqr, s0=NEAR_UP)
    assert np.array_equal(tr_a.states, tr_b.states)
    assert not np.allclose(tr_a.states, tr_c.states, atol=1e-8)


def test_noise_requires_a_generator():
    with pytest.raises(dipc.DipcError, match="rng"):
        dipc.simulate(P, Recorder(), START, 0.1, dipc.SimConfig(noise_std=STD))


@pytest.mark.parametrize("delay", [1, 3, 10])
def test_delay_shows_the_controller_an_old_state(delay):
    rec = Recorder()
    tr = dipc.simulate(P, rec, START, 0.5, dipc.SimConfig(delay=delay))
    seen = np.array(rec.seen)
    assert len(seen) == len(tr) and np.allclose(rec.seen_t, tr.t)
    for k in range(len(tr)):
        want = tr.states[k - delay] if k >= delay else START
        assert np.array_equal(seen[k], want), k
    # with noise on top: measured = state delay samples old + this sample's noise
    trn, seen_n = _noisy_run(3, delay=delay, duration=0.5)
    noise = seen_n[delay:] - trn.states[:-delay]
    assert np.allclose(noise.std(axis=0), STD, rtol=0.25)


def test_no_delay_sees_the_current_state():
    rec = Recorder()
    tr = dipc.simulate(P, rec, START, 0.2)
    assert np.array_equal(np.array(rec.seen), tr.states)


# ---- events and engines ----------------------------------------------------------------------

def test_mode_switch_events_have_time_mode_and_E2():
    tr = dipc.simulate(P, dipc.SwingUpController(P), START, 3.0)
    ev = tr.mode_switches()
    changes = [0] + [i for i in range(1, len(tr)) if tr.modes[i] != tr.modes[i - 1]]
    assert len(ev) == len(changes) >= 6
    assert [e.time for e in ev] == sorted(e.time for e in ev)
    for e, i in zip(ev, changes, strict=True):
        assert e.time == tr.t[i]
        assert e.data["mode"] == tr.mode_names[tr.modes[i]]
        assert abs(e.data["E2"] - sm.link2_energy(P, tr.states[i])) < 1e-12
    assert [e.data["mode"] for e in ev][-1] == "balance"


def _engines(cfg, rng_seed=None, duration=3.0, s0=START):
    out = []
    # k3 = 500: with a delay of 2 samples k3 = 1000 at 1 kHz is refused (unstable brake)
    config = dipc.SwingUpConfig(k3=500.0) if cfg.delay else None
    for engine in ("compiled", "python"):
        rng = None if rng_seed is None else np.random.default_rng(rng_seed)
        out.append(dipc.simulate(P, dipc.SwingUpController(P, config), s0, duration, cfg, rng=rng,
                                 engine=engine))
    return out


@pytest.mark.parametrize("cfg,seed", [
    (dipc.SimConfig(), None),
    (dipc.SimConfig(u1_max=8.0, u2_max=2.0, noise_std=(1e-4,) * 6, delay=2, record_every=1), 5),
], ids=["plain", "noise_delay_saturation"])
def test_engines_agree(cfg, seed):
    a, b = _engines(cfg, seed)
    assert len(a) == len(b)
    assert np.array_equal(a.modes, b.modes)
    assert np.array_equal(a.t, b.t) or np.max(np.abs(a.t - b.t)) < 1e-12
    assert np.max(np.abs(a.states - b.states)) <= 1e-12
    assert np.max(np.abs(a.inputs - b.inputs)) <= 1e-9
    assert a.stop_reason == b.stop_reason
    assert [(e.time, e.data["mode"]) for e in a.mode_switches()] == \
        [(e.time, e.data["mode"]) for e in b.mode_switches()]


def test_run_length_and_time_grid():
    tr = dipc.simulate(P, control.ConstantInput(0.0, 0.0), START, 0.5,
                       dipc.SimConfig(control_rate=200.0))
    assert len(tr) == 101
    assert np.allclose(tr.t, np.arange(101) / 200.0, rtol=0, atol=1e-12)
    assert np.array_equal(tr.states[0], START)
    assert tr.stop_reason == "duration" and not tr.events_named("stop")


# ---- work limits, run lengths and suspicious starts (issue 14, items 8, 11, 13) ---------------

import time  # noqa: E402
import warnings  # noqa: E402

from dipc.errors import DipcWarning  # noqa: E402
from dipc.sim import LIMITS, SimConfig  # noqa: E402


def _refused_fast(call, *fragments):
    """Refused with a one-line ConfigError holding every fragment, within a second: nothing
    was integrated or allocated first."""
    t0 = time.perf_counter()
    with pytest.raises(dipc.ConfigError) as info:
        call()
    assert time.perf_counter() - t0 < 1.0
    msg = str(info.value)
    assert "\n" not in msg
    for f in fragments:
        assert f in msg, (f, msg)
    return msg


@pytest.mark.parametrize("case", ["substeps", "memory", "python"])
def test_a_run_beyond_the_limits_is_refused_up_front(case):
    """The estimate is the product of the settings (samples × substeps, recorded samples ×
    bytes), checked against sim.LIMITS before anything runs; the message names the setting to
    change, the largest value that fits and the estimate."""
    c = dipc.SwingUpController(P)
    if case == "substeps":   # 8000 samples × 1e8 substeps = 8e11 RK4 steps
        _refused_fast(lambda: dipc.simulate(P, c, START, 8.0, SimConfig(substeps=10**8)),
                      "substeps = 100000000", f"≤ {LIMITS['rk4_steps'] // 8000}", "8e+11 RK4 steps")
    elif case == "memory":   # 1e8 recorded samples of 160 B
        _refused_fast(lambda: dipc.simulate(P, c, START, 1e5), "duration = 100000.0",
                      "1e+08 recorded samples", "1.6e+10 bytes", "record_every")
    else:                    # the Python engine's limit on controller calls
        n = LIMITS["python_samples"]
        _refused_fast(lambda: dipc.simulate(P, control.ConstantInput(), START, 2 * n / 1000.0,
                                            engine="python"), "duration", f"≤ {n / 1000:g} s",
                      "controller calls on the python engine")


def test_a_run_within_the_limits_is_not_refused():
    """Keeping every 1000th sample makes the memory of a long run small again."""
    c = dipc.SwingUpController(P)
    cfg = SimConfig(record_every=1000)
    tr = dipc.simulate(P, c, START, 20.0, cfg)
    assert len(tr) <= 20002 // 1000 + 2 and tr.t[-1] == pytest.approx(20.0)


def test_durations_shorter_than_one_control_period_are_refused():
    """A run shorter than one period has no control sample after its start (1e-9 s used to give
    a one-sample trajectory without a word); exactly one period is the shortest run."""
    c = dipc.SwingUpController(P)
    for d in (1e-9, 0.9e-3):
        _refused_fast(lambda d=d: dipc.simulate(P, c, START, d), "duration", "at least one control period",
                      "0.001 s at 1000 Hz")
    with pytest.raises(dipc.ConfigError, match="0.005 s at 200 Hz"):
        dipc.simulate_ivp(P, control.ConstantInput(), START, 4e-3, SimConfig(control_rate=200.0))
    assert len(dipc.simulate(P, c, START, 1e-3)) == 2


@pytest.mark.parametrize("start,fixes", [((0, 0, 90, 0, -120, 0), ("th1 = 90", "th2 = -120", "pi/2", "-2*pi/3")),
                                         ((0, 0, 1.45, 0, 180, 0), ("th2 = 180", "180° = pi"))])
def test_a_start_angle_in_degrees_warns_naming_the_fix(start, fixes):
    """|θ| > 4π (two turns) in a start state is almost surely degrees; the run still happens
    (an unwrapped angle is legal) but one warning says so and gives the radians to write."""
    with pytest.warns(DipcWarning) as rec:
        dipc.simulate(P, dipc.SwingUpController(P), start, 0.01)
    assert len(rec) == 1
    msg = str(rec[0].message)
    assert "\n" not in msg and "radians" in msg
    for f in fixes:
        assert f in msg, (f, msg)


def test_ordinary_starts_do_not_warn():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for s in (START, (0, 0, -math.pi / 2, 0, 0, 0), (0, 0, 2 * math.pi, 0, -4 * math.pi, 0)):
            dipc.simulate(P, dipc.SwingUpController(P), s, 0.01)


def test_one_noise_std_is_the_same_on_all_six_states():
    assert SimConfig(noise_std=0.01) == SimConfig(noise_std=(0.01,) * 6)
    for bad in ("0.1", None, (0.1,) * 5):
        with pytest.raises(dipc.ConfigError, match="noise_std"):
            SimConfig(noise_std=bad)
    with pytest.raises(dipc.ConfigError, match="th1_limits = 3.0: must be two numbers"):
        SimConfig(th1_limits=3.0)


# ---- simulate_many validates every argument before any work (items 8, 11) -------------------

TWO = np.array([dipc.PAPER_START] * 2)


@pytest.mark.parametrize("kwargs,fragments", [
    ({"duration": math.nan}, ("duration = nan", "finite")),
    ({"duration": math.inf}, ("duration = inf", "finite")),
    ({"duration": None}, ("duration = None", "a number of seconds")),
    ({"duration": "8"}, ("duration = '8'", "a number")),
    ({"duration": 1e-9}, ("duration = 1e-09", "at least one control period")),
    ({"seed": -1}, ("seed = -1", "integer ≥ 0")),
    ({"seed": 1.5}, ("seed = 1.5", "integer ≥ 0")),
    ({"trajectories": 0}, ("trajectories = 0", "≥ 1")),
    ({"threads": 0}, ("threads = 0", "an integer from 1")),
    ({"noise_std": ["a"] * 6}, ("noise_std", "numbers")),
    ({"noise_std": -0.1}, ("noise_std", "≥ 0")),
    ({"control_rate": 1e12}, ("control_rate = 1000000000000.0", "≤ 1.25e+08 Hz", "8e+12 RK4 steps")),
    ({"substeps": 10**9}, ("substeps = 1000000000", "≤ 125000", "RK4 steps")),
    ({"duration": 1e5, "noise_std": 1e-3}, ("duration = 100000.0", "sensor noise", "bytes")),
    ({"duration": 1e5, "trajectories": 1}, ("trajectories = 1", "2 trajectories", "bytes")),
], ids=lambda v: str(v) if not isinstance(v, dict) else ",".join(f"{k}={v[k]}" for k in v))
def test_simulate_many_refuses_bad_arguments_up_front(kwargs, fragments):
    _refused_fast(lambda: dipc.simulate_many(TWO, **kwargs), *fragments)


def test_simulate_many_takes_one_noise_std_for_all_six():
    a = dipc.simulate_many(TWO, duration=0.2, noise_std=1e-3, seed=3)
    b = dipc.simulate_many(TWO, duration=0.2, noise_std=(1e-3,) * 6, seed=3)
    np.testing.assert_array_equal(a["final_state"], b["final_state"])


def test_simulate_many_refuses_a_state_of_strings_and_warns_on_degrees():
    with pytest.raises(dipc.StateError, match="initial_states"):
        dipc.simulate_many([["a"] * 6])
    x = TWO.copy()
    x[1, 2] = 90.0
    with pytest.warns(DipcWarning, match=r"initial_states\[1\].th1 = 90.*pi/2"):
        dipc.simulate_many(x, duration=0.01)


@pytest.mark.parametrize("make", [lambda: dipc.LQRController(P), lambda: control.ConstantInput(0.3, -0.1)],
                         ids=["LQRController", "ConstantInput"])
def test_the_dipc_controllers_are_faces_of_the_registrys_and_both_engines_agree(make):
    """LQRController and ConstantInput are the registry's ``lqr`` and ``constant`` on the DIPC
    (one law each): the gain of the paper's analytic design equals the generic Riccati design on
    the generated plant's linearization to the precision of the two linearizations, and the
    compiled loop and the Python engine (a second implementation of the loop) give the same run."""
    from dipc.controllers.basic import Constant
    from dipc.controllers.lqr import LQR

    c = make()
    assert isinstance(c, (LQR, Constant))
    if isinstance(c, LQR):
        g = LQR(dipc.plant("dipc"), P, c.q, c.r, control_rate=c.control_rate)
        np.testing.assert_allclose(c.K, g.K, rtol=1e-9, atol=1e-9 * np.abs(g.K).max())
    runs = [dipc.simulate(P, c, NEAR_UP, 1.0, engine=e) for e in ("compiled", "python")]
    np.testing.assert_allclose(runs[0].states, runs[1].states, rtol=0, atol=1e-10)
    np.testing.assert_allclose(runs[0].inputs, runs[1].inputs, rtol=0, atol=1e-8)
