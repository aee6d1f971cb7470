"""The contracts of docs/architecture.md, followed literally: a toy controller and a toy plant
defined here get the one compiled loop, ``simulate_many`` and study axes (a study file sweeping
the toy controller's setting and the toy plant's parameter) without touching any other file;
the generic LQR; the registries; the loop cache."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

import dipc
from dipc import loop
from dipc._jit import njit
from dipc.core.controller import CompiledController
from dipc.core.plant import Plant
from dipc.core.registry import controller, controllers, plants, register_controller, register_plant
from dipc.core.settings import setting
from dipc.core.spaces import Space
from dipc.studies import InlineExecutor, run_study
from dipc.studies.spec import parse_study

# ---- a toy controller (the walkthrough of docs/architecture.md) ---------------------------------


@njit
def hold_prepare(c):
    return (c,)


@njit
def hold_reset(mem, c):
    mem[0] = 0.0


@njit
def hold_step(t, y, mem, c):
    mem[0] += 1.0
    return (c[0], 0.0)


@dataclass(frozen=True)
class HoldSettings:
    u: float = setting(0.0, "N", "the cart force held at every sample")


def register_hold():
    register_controller("hold", lambda plant, params=None, control_rate=None, **s: Hold(**s),
                        settings=HoldSettings)


class Hold:
    mode_names = ("hold",)

    def __init__(self, u):
        self.u, self.memory = u, np.zeros(1)

    def reset(self):
        self.memory[0] = 0.0

    def __call__(self, t, y):
        return (self.u, 0.0)

    def compiled(self):
        return CompiledController(hold_prepare, hold_reset, hold_step, np.array([self.u]),
                                  self.memory, metrics={"samples": 0})


def spring_x(x0, u, k, t, m=2.0):
    """The toy spring's position from rest at x0 under a constant force u (closed form)."""
    return u / k + (x0 - u / k) * np.cos(np.sqrt(k / m) * t)


def test_toy_controller_runs_on_the_compiled_batch_path():
    # on the toy plant below (one input: the loop takes the first of the step's two; the docs'
    # walkthrough runs the same controller on the DIPC's two), one loop for both walkthroughs
    register_hold()
    register_plant("spring", _spring)
    starts = np.array([[0.0, 0.0], [0.05, 0.0], [-0.1, 0.0]])
    r = dipc.simulate_many(starts, 1.0, plant="spring", controller="hold", u=2.0)
    assert np.all(r["samples"] == 1001)  # the metric slot: one step per sample, t = 0 … 1 s
    # a constant force on a mass on a spring: x = u/k + (x0 − u/k)·cos(√(k/m)·t)
    np.testing.assert_allclose(r["final_state"][:, 0], spring_x(starts[:, 0], 2.0, 8.0, 1.0),
                               rtol=1e-8)
    assert np.all(r["energy_spent"] > 0)


def test_toy_controller_gets_a_study_axis_from_its_settings(tmp_path):
    """The setting HoldSettings declares is an axis of a study of the toy controller (on the toy
    plant): each run ends at the closed form of a spring under the constant force u of its row."""
    register_hold()
    register_plant("spring", _spring)
    spec = parse_study('''
[study]
name = "hold"
plant = "spring"
controller = "hold"
duration = 1.0
metrics = ["success", "final_state"]
[fixed]
start = [0.0, 0.0]
[[sweep]]
name = "force"
u = {values = [0.0, 1.0, 2.0, 5.0]}
''')
    assert spec.axes.axes["u"].unit == "N" and "k3" not in spec.axes.axes
    res = run_study(spec, tmp_path / "out", InlineExecutor(), report=False)
    t = res.table.to_pydict()
    u = np.array(t["u"])
    np.testing.assert_allclose(t["final_x"], spring_x(0.0, u, 8.0, 1.0), rtol=1e-8, atol=1e-12)


# ---- a toy plant: a cart on a rail with a spring (closed-form solution) -------------------------

N_STATE, N_INPUT = 2, 1


@njit
def param_tuple(a):
    return (a[0], a[1])


@njit
def state_tuple(a):
    return (a[0], a[1])


@njit
def input_tuple(a):
    return (a[0],)


@njit
def store_input(a, u):
    a[0] = u[0]


@njit
def deriv(p, s, u):
    m, k = p
    return (s[1], (u[0] - k * s[0]) / m)


@njit
def rk4_step(p, s, u, h):
    k1 = deriv(p, s, u)
    k2 = deriv(p, (s[0] + 0.5 * h * k1[0], s[1] + 0.5 * h * k1[1]), u)
    k3 = deriv(p, (s[0] + 0.5 * h * k2[0], s[1] + 0.5 * h * k2[1]), u)
    k4 = deriv(p, (s[0] + h * k3[0], s[1] + h * k3[1]), u)
    return (s[0] + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]),
            s[1] + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]))


@njit
def energy(p, s):
    return 0.5 * p[0] * s[1] ** 2, 0.5 * p[1] * s[0] ** 2


@njit
def positions(p, s):
    return (s[0], 0.0)


class SpringParams:
    fields = ("m", "k")

    def __init__(self, m=2.0, k=8.0):
        self.m, self.k = float(m), float(k)

    def as_array(self):
        return np.array([self.m, self.k])

    def replace(self, **c):
        return SpringParams(**{**self.as_dict(), **c})

    def as_dict(self):
        return {"m": self.m, "k": self.k}


def _spring():
    return Plant("spring", __name__, Space(("x", "xd"), ("m", "m/s"), target=(0.0, 0.0),
                                           tol=(0.01, 0.05)),
                 Space(("f",), ("N",)), SpringParams.fields, SpringParams(), {}, SpringParams,
                 actuated=(0,), limits={"rail": 0})


def test_toy_plant_gets_the_loop_and_the_generic_lqr():
    register_plant("spring", _spring)
    register_hold()  # the toy controller at u = 0 is the open loop (the same compiled pair)
    assert "spring" in plants()
    spring = dipc.plant("spring")
    # open loop through the compiled loop: the closed-form oscillation x0·cos(ωt), ω = 2 rad/s
    starts = np.array([[0.1, 0.0], [0.2, 0.0]])
    r = dipc.simulate_many(starts, 1.0, plant="spring", controller="hold", u=0.0)
    np.testing.assert_allclose(r["final_state"][:, 0], starts[:, 0] * math.cos(2.0), rtol=1e-9)
    # a study-style sweep over a plant parameter: the spring constant per run
    r = dipc.simulate_many(np.tile([0.1, 0.0], (3, 1)), 1.0, plant="spring", controller="hold", u=0.0,
                           plant_k=[2.0, 8.0, 18.0])
    np.testing.assert_allclose(r["final_state"][:, 0], 0.1 * np.cos(np.sqrt([1.0, 4.0, 9.0])),
                               rtol=1e-6)
    # the LQR with real weights settles it; the rail ends a run that leaves it
    r = dipc.simulate_many(starts, 10.0, plant="spring", controller="lqr")
    assert r["success"].all()
    r = dipc.simulate_many(starts, 1.0, plant="spring", controller="hold", u=0.0, rail=0.15)
    assert list(r["stop_reason"]) == ["duration", "rail_limit"]
    assert spring.energy([0.1, 0.0]) == pytest.approx((0.0, 0.5 * 8.0 * 0.01))


def test_toy_plant_gets_study_axes_from_its_states_and_parameters(tmp_path):
    """A study of the toy plant sweeps its spring constant and its start: each row ends at the
    closed form x0·cos(√(k/m)·t)."""
    register_plant("spring", _spring)
    register_hold()
    spec = parse_study('''
[study]
name = "spring"
plant = "spring"
controller = "hold"
duration = 1.0
metrics = ["success", "final_state", "peaks"]
[[sweep]]
name = "k"
plant_k = {values = [2.0, 8.0, 18.0]}
start_x = {values = [0.05, 0.1]}
''')
    assert {"start_x", "start_xd", "plant_k", "model_m", "f_max", "rail"} <= set(spec.axes.axes)
    res = run_study(spec, tmp_path / "out", InlineExecutor(), report=False)
    t = res.table.to_pydict()
    k, x0 = np.array(t["plant_k"]), np.array(t["start_x"])
    np.testing.assert_allclose(t["final_x"], x0 * np.cos(np.sqrt(k / 2.0)), rtol=1e-6)
    assert t["max_abs_f"] == [0.0] * 6


# ---- the registries ---------------------------------------------------------------------------


def test_registries_list_the_built_ins():
    assert {"dipc", "pendubot", "triple"} <= set(plants())
    assert {"albahkali", "lqr"} <= set(controllers())
    with pytest.raises(dipc.ConfigError, match="plant = 'pendubott'.*did you mean 'pendubot'"):
        dipc.plant("pendubott")
    with pytest.raises(dipc.ConfigError, match="albahkali"):
        controller("albahkali", "pendubot")


def test_dipc_plant_faces_agree_with_the_model():
    p = dipc.plant("dipc")
    s = np.array(dipc.PAPER_START) + 0.1
    t, v = p.energy(s)
    assert t + v == pytest.approx(dipc.model.total_energy(dipc.PAPER, s), rel=1e-12)
    a, b = p.linearize()
    a0, b0 = dipc.model.linearize(dipc.PAPER, dipc.model.UPRIGHT)
    np.testing.assert_allclose(a, a0, atol=1e-6)
    np.testing.assert_allclose(b, b0, atol=1e-6)
    np.testing.assert_allclose(p.actuation, [[1, 0], [0, 1], [0, 0]])


@pytest.mark.parametrize("name", ["pendubot", "triple"])
def test_generated_plants_balance_under_the_generic_lqr_on_the_batch_path(name, rng):
    pl = dipc.plant(name)
    n = 50
    starts = np.tile(np.array(pl.state.target), (n, 1))
    ang = [j for j in range(pl.n_state) if pl.state.angles[j]]
    starts[:, ang] += rng.uniform(-0.03, 0.03, (n, len(ang)))
    r = dipc.simulate_many(starts, 10.0, plant=name, controller="lqr")
    assert r["success"].all(), r["final_state"][~r["success"]][:3]


def test_cache_fingerprint_covers_every_module():
    from dipc import _jit

    pkg = _jit.PACKAGE
    names = {p.relative_to(pkg).as_posix() for p in _jit.kernel_modules(pkg)}
    assert {"plants/dipc/_physics.py", "studies/roa.py", "loop/_template.py", "controllers/lqr.py"} <= names


def test_loop_refuses_kernels_it_cannot_import():
    def local():
        @njit
        def step(t, y, mem, c):
            return (0.0, 0.0)
        return step

    bad = CompiledController(hold_prepare, hold_reset, local(), np.zeros(1), np.zeros(1))
    with pytest.raises(dipc.ConfigError, match="top level of an importable module"):
        loop.loop_module("dipc.plants.dipc.kernels", bad)


# ---- Switch: swing-up controller, then the catch on its cost-to-go --------------------------


def test_switch_catches_at_the_first_sample_inside_the_catch_region():
    from dipc.controllers.switch import Switch
    from dipc.sim.runs import simulate_plant

    pl = dipc.plant("pendubot")
    # the impulse method's swing-up brings it in from hanging, caught by its LQR: the parts of the
    # registry's `impulse`, put together here (a single run of it is the loop test_dfki and
    # test_docs compile: a Switch's module is its two controllers' kernels, whatever the levels)
    parts = controller("impulse", pl)
    swing, catch = parts.swing, parts.catch
    sw = Switch(swing, catch, enter=parts.enter, leave=parts.leave)
    tr = simulate_plant(pl, sw, (-math.pi / 2, 0.0, 0.0, 0.0), 10.0)
    m = tr.scenario["metrics"]
    assert m["success"] and m["catches"] == 1
    # the catch's own cost-to-go, computed here from the record: the switch is at its first
    # sample at or below the enter level, and the mode record says so
    v = np.array([catch.cost_to_go(s) for s in tr.states])
    first = int(np.argmax(v <= sw.enter))
    assert v[0] > sw.enter and m["t_switch"] == pytest.approx(tr.t[first])
    assert m["t_catch"] == m["t_switch"]
    k = len(swing.mode_names)  # the swing's modes are 0 … k-1, then the catch's `balance`
    assert set(tr.modes[:first]) <= set(range(k)) and set(tr.modes[first:]) == {k}
    assert tr.mode_names[k] == "balance"


def test_switch_started_inside_is_the_catch_controller_alone():
    from dipc.controllers.lqr import LQR
    from dipc.controllers.switch import Switch
    from dipc.sim.runs import simulate_plant

    pl = dipc.plant("triple")
    catch = LQR(pl)
    # the registry's impulse swing (a single run of it is the loop test_impulse compiles), never
    # asked: started inside, the catch drives every sample
    swing = controller("impulse", pl).swing
    x0 = (0.0, 0.0, math.pi / 2 + 0.01, 0.0, -0.01, 0.0, 0.01, 0.0)
    a = simulate_plant(pl, Switch(swing, catch, 10.0), x0, 2.0)
    b = simulate_plant(pl, catch, x0, 2.0)
    np.testing.assert_array_equal(a.states, b.states)
    m = a.scenario["metrics"]
    assert m["catches"] == 1 and m["t_switch"] == 0.0
    assert set(a.modes) == {len(swing.mode_names)}  # balance from the first sample to the end


def test_realtime_face_of_any_compiled_controller():
    from dipc.controllers.lqr import LQR
    from dipc.realtime import FAULT, Realtime

    pl = dipc.plant("pendubot")
    ctrl = LQR(pl)
    rt = Realtime(ctrl, "pendubot", measurement_limits=(10.0, 100.0, 10.0, 100.0))
    y = (math.pi / 2 + 0.02, 0.1, -0.03, -0.2)
    u1, mode = rt.step_at(0.0, np.array(y))
    assert u1 == pytest.approx(ctrl(0.0, y)[0], rel=1e-12) and mode == 0
    assert rt.step_at(0.001, y)[0] == pytest.approx(u1, rel=1e-12)  # a tuple measurement too
    assert rt.step_at(0.002, (math.nan, 0.0, 0.0, 0.0)) == (0.0, FAULT)
    assert rt.step_at(0.003, (0.0, 1e3, 0.0, 0.0)) == (0.0, FAULT)  # beyond its bound
    with pytest.raises(dipc.StateError, match="4 numbers"):
        rt.step_at(0.004, np.zeros(5))


def test_simulate_runs_any_compiled_controller_and_notes_the_python_engine():
    import warnings

    from dipc.controllers.lqr import LQR
    from dipc.sim import _note_python_engine

    lqr = LQR(dipc.plant("dipc"))
    start = (0.0, 0.0, math.pi / 2 + 0.05, 0.0, -0.05, 0.0)
    a = dipc.simulate(dipc.PAPER, lqr, start, 1.0)
    assert a.scenario["engine"] == "compiled"
    b = dipc.simulate(dipc.PAPER, lqr, start, 1.0, engine="python")
    np.testing.assert_allclose(a.states, b.states, rtol=0, atol=1e-12)  # the same loop, twice

    class Slow:  # a controller with no compiled form
        mode_names = ("hold",)

        def reset(self):
            pass

        def __call__(self, t, y):
            return (0.0, 0.0)

    _note_python_engine.cache_clear()   # the note is given once per controller class
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        dipc.simulate(dipc.PAPER, Slow(), start, 0.01)
        dipc.simulate(dipc.PAPER, Slow(), start, 0.01)
    notes = [w for w in seen if "Python engine" in str(w.message)]
    assert len(notes) == 1 and "50x slower" in str(notes[0].message)  # once, with the cost
    with pytest.raises(dipc.ConfigError, match="a controller for the DIPC"):
        dipc.simulate(dipc.PAPER, LQR(dipc.plant("pendubot")), start, 0.01)
