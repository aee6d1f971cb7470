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
