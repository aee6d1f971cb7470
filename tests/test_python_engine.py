"""The Python engine for any plant (dipc.sim.python_engine): a controller with no compiled
form runs on the pendubot and the triple (refused before), and one controller run through
both engines gives the same trajectory.

Truth: the compiled closed loop (dipc.loop, numba) is a separate implementation of the same
sampled loop; the passive plant conserves its energy (a conservation law, to RK4's error).
"""

import numpy as np
import pytest

import dipc
from dipc.controllers.lqr import LQR
from dipc.sim.runs import RunSettings, simulate_plant

PLANTS = ("dipc", "pendubot", "triple")


class PythonOnly:
    """A plain Python controller (no compiled form): the generic LQR's law, called."""

    def __init__(self, lqr):
        self.lqr, self.mode_names = lqr, ("balance",)

    def __call__(self, t, measured):
        return self.lqr(t, measured)


def _near_up(pl):
    s = np.array(pl.state.target, dtype=float)
    s[[i for i, a in enumerate(pl.state.angles) if a]] += 0.03
    return s


@pytest.mark.parametrize("name", PLANTS)
def test_one_controller_through_both_engines_gives_one_trajectory(name):
    pl = dipc.plant(name)
    lqr = LQR(pl, control_rate=200.0)
    rs = RunSettings(control_rate=200.0, substeps=2, noise_std=1e-4, delay=1)
    s0 = _near_up(pl)
    push = [(0.5, np.r_[np.zeros(pl.n_state - 1), 0.2])]
    a = simulate_plant(pl, lqr, s0, 2.0, settings=rs, rng=np.random.default_rng(3),
                       engine="compiled", pushes=push)
    b = simulate_plant(pl, PythonOnly(lqr), s0, 2.0, settings=rs, rng=np.random.default_rng(3),
                       pushes=push)
    assert a.scenario["engine"] == "compiled" and b.scenario["engine"] == "python"
    assert a.stop_reason == b.stop_reason == "duration"
    np.testing.assert_array_equal(a.t, b.t)
    np.testing.assert_allclose(b.states, a.states, rtol=0, atol=1e-10)
    np.testing.assert_allclose(b.inputs, a.inputs, rtol=0, atol=1e-8)
    ma, mb = a.scenario["metrics"], b.scenario["metrics"]
    assert ma["success"] == mb["success"]
    for key in ("energy_spent", *(f"max_abs_{s}" for s in pl.state.names)):
        assert mb[key] == pytest.approx(ma[key], rel=1e-9, abs=1e-12), key
    # the push did act: the run differs from one without it
    c = simulate_plant(pl, PythonOnly(lqr), s0, 2.0, settings=rs, rng=np.random.default_rng(3))
    assert np.max(np.abs(c.states[-1] - b.states[-1])) > 1e-6


@pytest.mark.parametrize("name", PLANTS)
def test_the_python_engines_success_is_the_plants_settled_rule(name):
    """Started on the target without noise the LQR holds it exactly: a success; started
    hanging, 0.5 s cannot reach the top: not one. Both engines say so (the same-trajectory
    test above compares two runs that both fail)."""
    pl = dipc.plant(name)
    lqr = LQR(pl, control_rate=200.0)
    rs = RunSettings(control_rate=200.0, substeps=2)
    for start, want in ((np.array(pl.state.target, dtype=float), True), (pl.start, False)):
        for ctrl, engine in ((lqr, "compiled"), (PythonOnly(lqr), "python")):
            run = simulate_plant(pl, ctrl, start, 0.5, settings=rs, engine=engine)
            assert run.scenario["metrics"]["success"] is want, (engine, start)


@pytest.mark.parametrize("name", ("pendubot", "triple"))
def test_a_python_controller_on_the_passive_plant_conserves_energy(name):
    pl = dipc.plant(name)
    zero = (0.0,) * pl.n_input
    s0 = np.array(pl.state.target, dtype=float)
    s0[[i for i, a in enumerate(pl.state.angles) if a][0]] -= 1.0   # 1 rad from the top
    tr = simulate_plant(pl, lambda t, y: zero, s0, 2.0,
                        settings=RunSettings(control_rate=1000.0, substeps=4))
    e = np.array([sum(pl.energy(s)) for s in tr.states])
    swing = np.ptp([pl.energy(s)[1] for s in tr.states])
    assert swing > 0.1 * abs(e[0]) + 1e-3                # it moved
    assert np.max(np.abs(e - e[0])) < 1e-7 * max(1.0, swing)


def test_python_engine_stops_at_the_box_like_the_compiled_loop():
    pl = dipc.plant("pendubot")
    lqr = LQR(pl, control_rate=500.0)
    rs = RunSettings(control_rate=500.0, joint_limits={"joint1": (1.4, 1.75)})
    s0 = np.array([1.5707963267948966 + 0.15, 0.0, 0.0, 3.0])
    a = simulate_plant(pl, lqr, s0, 2.0, settings=rs, engine="compiled")
    b = simulate_plant(pl, lqr, s0, 2.0, settings=rs, engine="python")
    assert a.stop_reason == b.stop_reason == "joint1_limit"
    np.testing.assert_array_equal(a.t, b.t)
    np.testing.assert_allclose(b.states, a.states, rtol=0, atol=1e-10)


def test_bad_engine_and_rig_on_the_python_engine_are_one_line_errors():
    pl = dipc.plant("pendubot")
    with pytest.raises(dipc.ConfigError, match=r"^engine = 'fast': must be 'auto', 'compiled' or 'python'$"):
        simulate_plant(pl, LQR(pl), pl.state.target, 0.1, engine="fast")
    with pytest.raises(dipc.ConfigError, match="compiled form"):
        simulate_plant(pl, lambda t, y: (0.0,), pl.state.target, 0.1, engine="compiled")
    with pytest.raises(dipc.ConfigError, match="^rig = .*no rig on the Python engine"):
        simulate_plant(pl, lambda t, y: (0.0,), pl.state.target, 0.1,
                       settings=RunSettings(rig={"compute_delay": 1}))
    with pytest.raises(dipc.SimulationError, match=r"^controller = '2 inputs': must be 1, one per input$"):
        simulate_plant(pl, lambda t, y: (0.0, 1.0), pl.state.target, 0.1)
