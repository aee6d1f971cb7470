"""Hardening 0.2: the real-time step, the Gymnasium environments and the Python API refuse
what they cannot serve, in one line, and a refused sample changes nothing.

Truth: a refused sample is a sample never taken, so a loop that saw a glitch must give the
very commands of a twin loop that never saw it; sizes come from the documented limits
(dipc.sim.LIMITS); the seeded noise stream of an episode from a twin episode.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import dipc
from dipc import realtime
from dipc.realtime import FAULT, Realtime, RealtimeController
from dipc.rig import Rig

Y = np.array([0.0, 1.45, -2.09])     # the positions (x, θ1, θ2)
DT = 1e-3
MAX_TIME_GAP = getattr(realtime, "MAX_TIME_GAP", 1.0)


def _rig_rt(estimator, **kw):
    return Realtime(dipc.SwingUpController(dipc.PAPER), "dipc",
                    rig=Rig(encoder_counts=4096.0, estimator=estimator), **kw)


@pytest.mark.parametrize("estimator", ["observer", "difference"])
@pytest.mark.parametrize("glitch", [1.0, 1000.0])
def test_one_encoder_glitch_is_one_fault_and_changes_nothing(estimator, glitch):
    """The issue's scenario: y, then y with θ1 off by the glitch, then good samples. The glitch
    is FAULT with zero inputs, and every later sample gets the command of a twin loop that
    never saw it (it used to give 8360 N / −7e27 N and then NaN estimates and FAULT for ever)."""
    rt, twin = _rig_rt(estimator), _rig_rt(estimator)
    assert rt.step_at(0.0, Y) == twin.step_at(0.0, Y)
    memory = rt.memory.copy()
    assert rt.step_at(DT, Y + [0.0, glitch, 0.0]) == (0.0, 0.0, FAULT)
    np.testing.assert_array_equal(rt.memory, memory)
    for k in range(2, 8):
        got, want = rt.step_at(k * DT, Y), twin.step_at(k * DT, Y)
        assert got == want and got[2] != FAULT
        np.testing.assert_array_equal(rt.estimate, twin.estimate)
    assert np.all(np.isfinite(rt.estimate)) and abs(rt.estimate[3]) < 1.0


@pytest.mark.parametrize("estimator", ["observer", "difference"])
def test_a_real_motion_within_the_plausible_rate_is_served(estimator):
    """The rule is a rate: a move of 0.09 rad in 1 ms (90 rad/s, under the 100 rad/s default)
    is served; 0.3 rad in the next 1 ms is refused, and served 5 ms later (60 rad/s since the
    last accepted sample), the estimator carried over the refused samples: the difference's
    rate is then the mean rate since the last accepted sample, 0.3 rad / 5 ms."""
    rt = _rig_rt(estimator)
    assert rt.rate_limits == (10.0, 100.0, 100.0)
    rt.step_at(0.0, Y)
    assert rt.step_at(DT, Y + [0.0, 0.09, 0.0])[2] != FAULT
    assert rt.step_at(2 * DT, Y + [0.0, 0.39, 0.0])[2] == FAULT      # 300 rad/s
    assert rt.step_at(6 * DT, Y + [0.0, 0.39, 0.0])[2] != FAULT      # 60 rad/s
    if estimator == "difference":
        assert rt.estimate[3] == pytest.approx(0.3 / (5 * DT), rel=1e-9)
    assert rt.step_at(7 * DT, Y + [0.0, 0.39, 0.0])[2] != FAULT


def test_an_implausible_estimate_is_a_fault_with_the_estimator_restored():
    """A jump within its slack (two encoder steps) whose difference is a rate beyond the
    coordinate's plausible rate: the estimate is refused, and the loop goes on as its twin."""
    rt, twin = (_rig_rt("difference", rate_limits=(10.0, 1.0, 1.0)) for _ in range(2))
    rt.step_at(0.0, Y), twin.step_at(0.0, Y)
    step = 2 * math.pi / 4096
    assert rt.step_at(DT, Y + [0.0, 1.5 * step, 0.0]) == (0.0, 0.0, FAULT)   # 2.3 rad/s > 1
    assert rt.step_at(2 * DT, Y) == twin.step_at(2 * DT, Y)


@pytest.mark.parametrize("bad", [(1.0, 1.0), (0.0, 1.0, 1.0), ("1", 1.0, 1.0), 5.0])
def test_rate_limits_are_validated(bad):
    with pytest.raises(dipc.StateError, match="rate_limits = .*3 numbers > 0"):
        _rig_rt("observer", rate_limits=bad)


@pytest.fixture(scope="module")
def rtc():
    r = RealtimeController(dipc.PAPER)
    r.warm_up()
    return r


@pytest.mark.parametrize("t2", [0.5 - 1e-3, 0.5 + MAX_TIME_GAP + 1e-3, 1e9])
def test_step_at_refuses_time_going_back_or_jumping(rtc, t2):
    start = np.array(dipc.PAPER_START)
    for r, y in ((rtc, start), (_rig_rt("observer"), Y)):
        r.reset()
        r.step_at(0.5, y)
        memory = r.memory.copy()
        with pytest.raises(dipc.StateError, match=r"t = .*not before the last step's time 0\.5 s"):
            r.step_at(t2, y)
        np.testing.assert_array_equal(r.memory, memory)
        assert r.step_at(0.5 + 1e-3, y)[-1] != FAULT    # the run goes on
        r.reset()
        assert r.step_at(t2, y)[-1] != FAULT              # a new run starts at any time


@pytest.mark.parametrize("bad", [np.ones(6, dtype=bool), [True] * 6, ["1.5"] * 6,
                                 ("0", "0", "1.5", "0", "0", "0"), [0.0] * 5 + [False]])
def test_booleans_and_strings_are_not_measurements(rtc, bad):
    rtc.reset()
    with pytest.raises(dipc.StateError, match="measured_state"):
        rtc.step(bad)
    with pytest.raises(dipc.StateError, match="measured_state"):
        rtc.step_at(0.0, bad)
    rt = _rig_rt("observer")
    with pytest.raises(dipc.StateError, match="measured_state"):
        rt.step_at(0.0, bad[-3:])


@pytest.mark.parametrize("bad", [object(), "lqr", None])
def test_realtime_refuses_what_is_not_a_controller(bad):
    with pytest.raises(dipc.StateError, match="controller = .*compiled"):
        Realtime(bad)


def test_realtime_refuses_what_is_not_a_plant():
    with pytest.raises(dipc.DipcError, match="plant"):
        Realtime(dipc.SwingUpController(dipc.PAPER), plant=object())


# ---- the controllers' Python face (items 11, 13) ----------------------------------------------

@pytest.mark.parametrize("t, measured, field", [
    (0.0, np.zeros(5), "measured"), (0.0, np.full(6, np.nan), "measured.x = nan"),
    (math.nan, np.array(dipc.PAPER_START), "t = nan"), (0.0, ["a"] * 6, "measured"),
    (0.0, [True] * 6, "measured"), ("0", np.zeros(6), "t = '0'")])
def test_a_controller_call_refuses_what_is_not_a_time_and_six_numbers(t, measured, field):
    """5 numbers raised an IndexError, a NaN measurement gave (nan, nan) inputs."""
    for c in (dipc.SwingUpController(dipc.PAPER), dipc.control.LQRController(dipc.PAPER),
              dipc.control.BrakeController(dipc.PAPER)):
        with pytest.raises(dipc.StateError, match=f"^{field}.*: must be") as info:
            c(t, measured)
        assert "\n" not in str(info.value)


def test_a_controller_call_takes_lists_and_tuples_as_before():
    y = list(dipc.PAPER_START)
    a, b = dipc.SwingUpController(dipc.PAPER), dipc.SwingUpController(dipc.PAPER)
    assert a(0.0, y) == b(0, np.array(y)) and a(1e-3, tuple(y)) == b(1e-3, np.array(y))


# ---- run sizes near the float limit and work the limits did not count (items 3, 5) -------------

def _one_line(call, cls, *fragments):
    with pytest.raises(cls) as info:
        call()
    msg = str(info.value)
    assert "\n" not in msg and len(msg) < 600, msg
    for f in fragments:
        assert f in msg, (f, msg)
    return msg


@pytest.mark.parametrize("duration, rate, field", [(1e308, 1000.0, "duration = 1e+308"),
                                                   (8.0, 1e308, "control_rate = 1e+308"),
                                                   (1e308, 1e308, "control_rate = 1e+308")])
def test_a_size_near_the_float_limit_is_refused_not_overflowed(duration, rate, field):
    """int(round(d · rate)) of an infinite product raised OverflowError before the check."""
    from dipc.sim import SimConfig, check_run_size

    _one_line(lambda: check_run_size(duration, SimConfig(control_rate=rate)), dipc.ConfigError,
              field, "RK4 steps", "LIMITS['rk4_steps']")


@pytest.mark.parametrize("args, field", [
    (("simulate", "--control-rate", "1e308"), "control_rate = 1e+308"),
    (("simulate", "--duration", "1e308"), "duration = 1e+308"),
    (("info", "--k3", "1e308", "--control-rate", "1e308"), "control_rate = 1e+308")])
def test_the_cli_refuses_sizes_near_the_float_limit_in_one_line(args, field, tmp_path):
    from _cli import one_line_error, run

    extra = ("--out", tmp_path / "o") if args[0] == "simulate" else ()
    one_line_error(run(*args, *extra), field, "RK4 steps")


def test_a_study_of_a_rate_near_the_float_limit_is_refused_without_a_warning(tmp_path):
    import warnings

    from _cli import one_line_error, run

    f = tmp_path / "big.toml"
    f.write_text('[study]\nname = "big"\nduration = 8.0\n[[sweep]]\nname = "r"\n'
                 "control_rate = [1e308]\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        one_line_error(run("study", f, "--check"), "RK4 steps")


def test_the_predictors_roll_forward_is_counted():
    """Each sample of a rig with an observer and prediction takes substeps × (1 + 1 + delay +
    compute_delay) RK4 steps (the plant, the observer's model, the roll-forward over the
    delays: dipc.loop._estimator); 1e6 samples of computation delay on a 1 s run ran past
    60 s, counted as 1000 steps."""
    from dipc.sim import LIMITS, SimConfig, check_run_size

    def cfg(dc, delay=0):
        return SimConfig(delay=delay, rig=Rig(estimator="observer", predict=True, compute_delay=dc))

    most = LIMITS["rk4_steps"] // 1000 - 2 - 3     # a 1 s run at 1 kHz, 3 samples of delay
    assert check_run_size(1.0, cfg(most, 3)) == 1000
    _one_line(lambda: check_run_size(1.0, cfg(most + 1, 3)), dipc.ConfigError,
              f"rig.compute_delay = {most + 1}", f"≤ {most} ", "observer's 1", "prediction's")
    _one_line(lambda: check_run_size(1.0, cfg(10**6)), dipc.ConfigError, "rig.compute_delay = 1000000")


def test_the_realistic_profile_with_a_huge_compute_delay_is_refused(tmp_path):
    from _cli import one_line_error, run

    one_line_error(run("simulate", "--profile", "realistic", "--set", "rig.compute_delay=1000000",
                       "--duration", "1", "--out", tmp_path / "o"), "rig.compute_delay = 1000000")


# ---- the Gymnasium environments (items 5, 6, 9, 11) -------------------------------------------

gym = pytest.importorskip("gymnasium")
import dipc.envs  # noqa: E402,F401  (registers the environments)


@pytest.mark.parametrize("kw, fragments", [
    ({"substeps": 10**9}, ("substeps = 1000000000", "≤ 400000", "RK4 steps")),
    ({"control_rate": 1e12}, ("control_rate = 1000000000000.0", "RK4 steps")),
    ({"duration": 1e15}, ("duration = 1000000000000000.0", "≤ 1e+06 s", "RK4 steps")),
    ({"duration": 1e308}, ("duration = 1e+308", "RK4 steps")),
    ({"delay": 10**9}, ("delay = 1000000000", "bytes", "LIMITS['bytes']")),
])
def test_an_environment_beyond_the_limits_is_refused(kw, fragments):
    """An episode is one run: its RK4 steps (steps × substeps) and its memory (the delay line
    of delay + 1 states) within dipc.sim.LIMITS; substeps = 1e9 took 103 s a step, delay =
    1e9 raised MemoryError."""
    _one_line(lambda: gym.make("dipc/DIPCSwingUp-v0", **kw), dipc.ConfigError, *fragments)


def test_an_environment_at_the_limit_is_made():
    from dipc.sim import LIMITS

    sub = LIMITS["rk4_steps"] // 2500        # 10 s at 250 Hz
    assert gym.make("dipc/DIPCSwingUp-v0", substeps=sub).unwrapped.settings.substeps == sub
    _one_line(lambda: gym.make("dipc/DIPCSwingUp-v0", substeps=sub + 1), dipc.ConfigError,
              f"≤ {sub} ")


def test_a_vector_environment_beyond_the_memory_limit_is_refused():
    _one_line(lambda: gym.make_vec("dipc/DIPCSwingUp-v0", num_envs=10**9), dipc.ConfigError,
              "num_envs = 1000000000", "bytes", "LIMITS['bytes']")


@pytest.mark.parametrize("bad", ["ab", [np.nan, 0.0], [True, False], [[0.0, 0.0]]])
def test_a_refused_action_changes_nothing_of_the_seeded_episode(bad):
    """step([nan, 0]) drew the sensor's noise before refusing, so the seeded episode changed;
    step("ab") raised NumPy's ValueError."""
    env, twin = (gym.make("dipc/DIPCSwingUp-v0", noise_std=0.01).unwrapped for _ in range(2))
    env.reset(seed=3), twin.reset(seed=3)
    with pytest.raises(dipc.ConfigError, match="action = .*finite numbers in"):
        env.step(bad)
    for _ in range(3):
        np.testing.assert_array_equal(env.step([0.3, -0.1])[0], twin.step([0.3, -0.1])[0])


def test_a_refused_vector_action_changes_nothing():
    kw = {"num_envs": 2, "noise_std": 0.01, "duration": 0.008}   # two steps an episode
    vec, twin = (gym.make_vec("dipc/DIPCSwingUp-v0", **kw) for _ in range(2))
    vec.reset(seed=5), twin.reset(seed=5)
    a = np.full((2, 2), 0.2)
    for _ in range(2):
        vec.step(a), twin.step(a)            # the episodes end: the next step restarts them
    for bad in (np.full((2, 2), np.nan), "ab"):
        with pytest.raises(dipc.ConfigError, match="actions = "):
            vec.step(bad)
    for _ in range(3):
        np.testing.assert_array_equal(vec.step(a)[0], twin.step(a)[0])


# ---- error lines echo a bounded value (item 6) -----------------------------------------------

def test_a_long_key_of_a_params_file_is_echoed_cut(tmp_path):
    from _cli import one_line_error, run

    f = tmp_path / "p.toml"
    f.write_text("a" * 5000 + " = 1.0\n")
    line = one_line_error(run("simulate", "--params", f, "--out", tmp_path / "o"),
                          "unknown key", "(5,000 characters)")
    assert len(line) < 400


def test_a_params_file_beyond_its_size_is_refused_before_it_is_read(tmp_path):
    from _cli import one_line_error, run
    from dipc.plant_scenario import MAX_PARAMS_FILE

    f = tmp_path / "p.toml"
    f.write_text("a" * (MAX_PARAMS_FILE + 1) + " = 1.0\n")
    one_line_error(run("simulate", "--params", f, "--out", tmp_path / "o"),
                   "at most 1,000,000 bytes")


def test_field_error_cuts_a_long_value_and_keeps_one_line():
    from dipc.errors import MAX_ECHO, ConfigError, field_error

    msg = str(field_error(ConfigError, "k" * 1000, "v" * 10**6, "short"))
    assert len(msg) < 3 * MAX_ECHO and msg.endswith(": must be short") and "\n" not in msg
    assert "\n" not in str(field_error(ConfigError, "a", np.zeros((3, 3)), "x"))
