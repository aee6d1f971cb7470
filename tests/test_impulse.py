"""The general impulse–momentum controller (``impulse``) against the paper's supervisor on the
DIPC, and its packaging (settings refused in one line, a fresh compiled memory)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import dipc
from dipc.core.registry import controller
from dipc.errors import ConfigError
from dipc.runs import RunSettings, simulate_plant


def _switches(traj):
    return [(round(e.time, 6), e.data["mode"]) for e in traj.events if e.name == "mode"]


@pytest.mark.parametrize("box", ["ideal", "paper"])
def test_dipc_through_the_general_controller_is_the_papers(box):
    """From the paper's start (34), the general controller with the cart held makes the
    supervisor's maneuvers: every mode switch at the same sample, the same pump end and catch
    (the LQR: the same Q, R through the generic design), and the same states; in the paper's box
    too (|u1| ≤ 22.3 N, |u2| ≤ 6.35 N·m known to both: the held cart's law kept first)."""
    pl = dipc.plant("dipc")
    lim = {"ideal": None, "paper": (22.3, 6.35)}[box]
    rs = RunSettings(control_rate=1000.0, u_max=lim)
    known_a = {} if lim is None else {"u1_max": lim[0], "u2_max": lim[1]}
    known_g = {} if lim is None else {"u_max": list(lim)}
    paper = simulate_plant("dipc", "albahkali", pl.start, 3.0, settings=rs,
                           controller_settings_=known_a)
    general = simulate_plant("dipc", "impulse", pl.start, 3.0, settings=rs,
                             controller_settings_=known_g)
    if lim is not None:   # the limits did bind
        assert np.max(np.abs(paper.inputs[:, 1])) == pytest.approx(6.35)
    assert _switches(paper) == _switches(general)
    assert sum(m == "drive_ccw" or m == "drive_cw" for _, m in _switches(paper)) >= 4
    mp, mg = paper.scenario["metrics"], general.scenario["metrics"]
    assert mg["swing_t_pump_end"] == mp["t_pump_end"] and mg["t_catch"] == mp["t_catch"]
    assert mg["swing_maneuvers"] == mp["maneuvers"]
    np.testing.assert_allclose(general.states, paper.states, rtol=0, atol=1e-8)


def test_compiled_memory_starts_reset():
    """A run that is never caught reports NaN for the times that never came (the compiled
    Switch's memory starts as its reset leaves it, not as zeros)."""
    pl = dipc.plant("pendubot")
    tr = simulate_plant(pl, "impulse", pl.start, 0.1, params=pl.preset("dfki_c1"),
                        settings=RunSettings(control_rate=500.0, substeps=1, u_max=(6.0,)))
    m = tr.scenario["metrics"]
    assert math.isnan(m["t_switch"]) and math.isnan(m["swing_t_pump_end"])
    assert tr.events[0].data["mode"] == "approach"


@pytest.mark.parametrize("kw, field", [({"k3": 1000.0}, "k3"), ({"alpha": 2.0}, "alpha"),
                                       ({"k1_drain": -0.5}, "k1_drain")])
def test_bad_settings_are_one_line_errors(kw, field):
    with pytest.raises(ConfigError) as err:
        controller("impulse", dipc.plant("pendubot"), control_rate=500.0, **kw)
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith(field)


def test_triple_swings_up_from_hanging_holding_the_cart_and_link1():
    """The triple pendulum on a cart from all links hanging (ideal box, 1 kHz): the approach
    takes the cart to 0, link 1 upright and link 2 into its interval; from then on the cart and
    link 1 stay held (rest-to-rest maneuvers of link 2 pump link 3) until the LQR catches, and
    the run ends balanced."""
    pl = dipc.plant("triple")
    tr = simulate_plant(pl, "impulse", pl.start, 12.0, settings=RunSettings(control_rate=1000.0),
                        controller_settings_={"approach_w1": 4.0, "approach_w_hold": 2.0})
    m = tr.scenario["metrics"]
    assert m["success"] and m["swing_maneuvers"] >= 1
    modes = np.array(tr.mode_names)[tr.modes]
    pump = np.isin(modes, ["hold", "drive_ccw", "drive_cw", "brake", "coast"])
    assert pump.sum() > 100
    s = tr.states[pump]
    th1_err = (s[:, 2] - math.pi / 2 + math.pi) % (2 * math.pi) - math.pi
    assert np.max(np.abs(s[:, 0])) < 2e-3 and np.max(np.abs(th1_err)) < 2e-3
    psi = (s[:, 2] + s[:, 4] - math.pi / 2 + math.pi) % (2 * math.pi) - math.pi
    assert np.max(np.abs(psi)) <= 0.2 + 1e-3          # link 2 within its interval (α = 0.2)


def test_the_triple_with_nothing_chosen_swings_up_from_hanging():
    """`dipc simulate --plant triple --initial-state=0,0,-pi/2,0,0,0,0,0 --duration 20` (the
    scenario the CLI builds from --plant alone): the triple's default controller is the swing-up
    with its default settings (a balance LQR from hanging diverged: non-finite at 0.8 s), and it
    ends upright within the plant's own tolerances (angles taken modulo a turn)."""
    from dipc.controllers.impulse import ImpulseSettings
    from dipc.scenario import from_dict

    pl = dipc.plant("triple")
    sc = from_dict({"plant": {"kind": "triple"}, "duration": 20.0,
                    "initial_state": [0.0, 0.0, -math.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0]})
    assert sc.controller == "impulse"
    defaults = ImpulseSettings()
    assert all(v == getattr(defaults, k) for k, v in dict(sc.settings).items())
    tr = sc.run()
    e = tr.states[-1] - np.array(pl.state.target)
    ang = np.array(pl.state.angles, dtype=bool)
    e[ang] = (e[ang] + math.pi) % (2 * math.pi) - math.pi
    assert np.all(np.isfinite(tr.states[-1])) and np.all(np.abs(e) <= np.array(pl.state.tol))


def _benchmark(name):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "benchmarks" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"bench_{name}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_triples_random_starts_are_reproducible_from_their_seed():
    """benchmarks/triple.py's 200 starts: the DIPC benchmark's distribution (θ1 over a full turn
    about upright, θ2 in [−π, π)) with θ3 like θ2, at rest, the cart at 0, drawn in that order
    from numpy's default generator of the seed; the same seed gives the same set."""
    tb = _benchmark("triple")
    s = tb.random_starts(200)
    rng = np.random.default_rng(tb.SEED)
    np.testing.assert_array_equal(s[:, 2], rng.uniform(-math.pi / 2, 3 * math.pi / 2, 200))
    np.testing.assert_array_equal(s[:, 4], rng.uniform(-math.pi, math.pi, 200))
    np.testing.assert_array_equal(s[:, 6], rng.uniform(-math.pi, math.pi, 200))
    assert np.all(s[:, [0, 1, 3, 5, 7]] == 0.0)
    np.testing.assert_array_equal(tb.random_starts(200), s)
    assert not np.array_equal(tb.random_starts(200, seed=1), s)
    from dipc.benchmark import SEED

    assert tb.SEED == SEED


_PEND_SETTINGS = dict(k3=100.0, alpha=0.43, k1=2.1, phi_target=0.0, approach_w1=10.7,
                      approach_a1_max=45.0, rest_tol=0.1, catch_level=5.0, r=[3.0], u_max=[6.0],
                      q=[1 / 0.2**2, 1 / 2.0**2, 1 / 0.2**2, 1 / 5.0**2])  # (the catch's
# weights given: the defaults are looked up by the plant's name)


def test_a_plant_registered_here_gets_its_step_face_with_no_controller_edit(monkeypatch):
    """A plant the controller code has never heard of (registered here, by name, on the
    pendubot's kernels) gets the impulse controller: its roles come from its own state and
    actuation, its step face is rendered from its kernels, and it swings up from hanging and is
    caught exactly as the pendubot of the same kernels and parameters is (examples/
    pendubot_impulse.toml). Before the faces were generated, ``impulse`` knew three plant names
    and refused any other."""
    from dipc.controllers import impulse
    from dipc.core import registry
    from dipc.core.plant import Plant

    pend = dipc.plant("pendubot")
    twin = Plant("pendubot_twin", pend.kernels, pend.state, pend.inputs, pend.param_fields,
                 pend.params, pend.presets, pend.make_params, actuated=pend.actuated,
                 limits=pend.limits, description="the pendubot under another name",
                 start=pend.start)
    monkeypatch.setitem(registry._PLANT_FACTORIES, "pendubot_twin", lambda: twin)
    monkeypatch.setitem(registry._PLANTS, "pendubot_twin", twin)
    assert dipc.plant("pendubot_twin") is twin
    rs = RunSettings(control_rate=500.0, substeps=1, u_max=(6.0,))
    p = pend.preset("dfki_c1")
    runs = [simulate_plant(pl, impulse.make(pl, params=p, control_rate=500.0, **_PEND_SETTINGS),
                           pl.start, 10.0, params=p, settings=rs) for pl in (twin, pend)]
    assert runs[0].scenario["metrics"]["success"]
    assert _switches(runs[0]) == _switches(runs[1])
    np.testing.assert_array_equal(runs[0].states, runs[1].states)


def test_the_step_faces_are_rendered_per_plant_kernels_and_input_count():
    """One template, one face per plant: each rendered module imports its own plant's kernels
    and returns one input per actuated joint; a chain whose last joint is driven is refused in
    one line naming the plant."""
    import sys

    from dipc.controllers.impulse import chain_roles, step_face

    for name, n_in in (("pendubot", 1), ("dipc", 2), ("triple", 3)):
        pl = dipc.plant(name)
        face = step_face(pl)
        text = open(sys.modules[face.py_func.__module__].__file__, encoding="utf-8").read()
        assert f"from {pl.kernels} import energy" in text
        assert "return (" + ", ".join(f"u[{i}]" for i in range(n_in)) + ",)" in text
    with pytest.raises(ConfigError) as err:
        chain_roles(dipc.plant("double_pendulum"))
    assert "\n" not in str(err.value) and "double_pendulum" in str(err.value)


def test_the_two_settings_classes_declare_their_shared_fields_once():
    """SwingUpConfig (the paper's) and ImpulseSettings share one base: each field both have is
    declared there alone (k3 is redeclared only for its defaults: the paper's 1000, impulse's
    None = the control rate if lower), in the same order with the same defaults, and a bad
    value of a shared field is refused by both with the same one line."""
    import dataclasses

    from dipc.control import SwingUpConfig
    from dipc.controllers._swing_base import SwingSettings
    from dipc.controllers.impulse import ImpulseSettings

    base = [f.name for f in dataclasses.fields(SwingSettings)]
    for cls in (SwingUpConfig, ImpulseSettings):
        assert issubclass(cls, SwingSettings)
        assert [f.name for f in dataclasses.fields(cls)][:len(base)] == base
        assert set(cls.__dict__["__annotations__"]) & set(base) == {"k3"}
    a, b = SwingUpConfig(), ImpulseSettings()
    assert all(getattr(a, n) == getattr(b, n) for n in base if n != "k3")
    for bad in ({"margin": 1.5}, {"phi_target": 1.0}, {"lost_level": 0.5}, {"t_stall": True}):
        msgs = []
        for cls in (SwingUpConfig, ImpulseSettings):
            with pytest.raises(ConfigError) as err:
                cls(**bad)
            msgs.append(str(err.value))
        assert msgs[0] == msgs[1] and "\n" not in msgs[0] and msgs[0].startswith(next(iter(bad)))
