"""The paper's batch face and the generic batch: one path, one draw order, and bad sizes refused.

``dipc.simulate_many`` is a face of ``dipc.runs.simulate_many_plant`` for the paper's pair: the
same seed gives the same random numbers through both, in the order ``run_prepared`` documents
(one noise seed per run from ``default_rng(seed)``, then the rig's model errors in run order
from ``default_rng([seed, 1])``). Sizes a batch cannot take are refused in one line.
"""

import math

import numpy as np
import pytest

import dipc
from dipc.batch import METRIC_KEYS, simulate_many
from dipc.rig import Rig, draw_model_error
from dipc.runs import simulate_many_plant

P = dipc.PAPER
STARTS = np.array([dipc.PAPER_START, [0.05, 0.0, 1.3, 0.0, -1.0, 0.0],
                   [0.0, 0.0, -1.5, 0.0, 0.3, 0.0]])
NOISE = (0.0, 0.0, 1e-4, 1e-3, 1e-4, 1e-3)


def _one_line(exc) -> str:
    msg = str(exc.value)
    assert "\n" not in msg and msg
    return msg


def test_the_paper_face_and_the_generic_batch_give_the_same_runs():
    """A rig with a model error and input noise, sensor noise, one seed: bit-equal results
    through the paper's face and through the registry's pair (different draw orders gave
    different plants before)."""
    rig = Rig(model_error=0.05, input_noise_std=(0.5, 0.05))
    face = simulate_many(STARTS, 1.0, seed=4, rig=rig, noise_std=NOISE, k3=800.0)
    generic = simulate_many_plant(STARTS, 1.0, plant="dipc", controller="albahkali", seed=4,
                                  rig=rig, noise_std=NOISE, k3=800.0)
    pairs = {"final_state": "final_state", "t_balance": "t_catch", "t_end": "t_end",
             "energy_spent": "energy_spent", "maneuvers": "maneuvers", "t_pump_end": "t_pump_end",
             "success": "success", "stop_reason": "stop_reason"}
    for mine, theirs in pairs.items():
        np.testing.assert_array_equal(np.asarray(face[mine]), np.asarray(generic[theirs]), err_msg=mine)
    np.testing.assert_array_equal(face["max_abs_u1"], generic["max_abs_u"][:, 0])
    np.testing.assert_array_equal(face["max_abs_x_before_balance"],
                                  generic["max_abs_state_before_catch"][:, 0])
    assert len({tuple(r) for r in face["final_state"].round(9)}) == 3   # the draws did act


def test_the_model_errors_are_drawn_in_run_order_from_seed_1():
    """The documented order, rebuilt by hand: the plants drawn in run order from
    default_rng([seed, 1]) given as the simulated plants, without a model error, give the same
    runs (the rig's path of the loop with nothing else on equals the ideal loop to 1e-12)."""
    seed, frac = 6, 0.1
    rng = np.random.default_rng([seed, 1])
    drawn = [draw_model_error(P, frac, rng) for _ in range(len(STARTS))]
    by_rig = simulate_many(STARTS, 1.0, seed=seed, rig=Rig(model_error=frac))
    by_hand = simulate_many(STARTS, 1.0, seed=seed, plant=drawn)
    np.testing.assert_allclose(by_rig["final_state"], by_hand["final_state"], rtol=0, atol=1e-9)
    assert np.abs(by_rig["final_state"] - simulate_many(STARTS, 1.0)["final_state"]).max() > 1e-6


def test_the_first_runs_of_a_batch_draw_what_a_smaller_batch_draws():
    """Noise seeds and model errors come from two streams, each in run order: the first two
    runs of a batch of three are the batch of those two (in the generic batch too, whose model
    errors were drawn after all the noise seeds)."""
    kw = dict(plant="dipc", controller="albahkali", seed=9, noise_std=NOISE,
              rig=Rig(model_error=0.1, input_noise_std=(0.3, 0.0)))
    three = simulate_many_plant(STARTS, 1.0, **kw)
    two = simulate_many_plant(STARTS[:2], 1.0, **kw)
    np.testing.assert_array_equal(three["final_state"][:2], two["final_state"])
    np.testing.assert_array_equal(three["energy_spent"][:2], two["energy_spent"])


def test_an_overflowing_control_rate_is_refused_in_one_line():
    with pytest.raises(dipc.DipcError) as exc:
        simulate_many(STARTS, 8.0, control_rate=1e308)
    msg = _one_line(exc)
    assert msg.startswith("control_rate = 1e+308") and "≤ 1.25e+08 Hz" in msg


@pytest.mark.parametrize("face", ["paper", "pendubot"])
def test_an_oversized_run_of_a_batch_is_named(face):
    """Run 2 alone at 1e308 Hz: its refusal names the run, on the paper pair's face and on
    another pair's (that one's size check ran outside the run-naming try)."""
    rates = [1000.0, 1000.0, 1e308]
    with pytest.raises(dipc.DipcError) as exc:
        if face == "paper":
            simulate_many(STARTS, 8.0, control_rate=rates)
        else:
            simulate_many_plant(np.zeros((3, 4)), 8.0, plant="pendubot", control_rate=rates)
    msg = _one_line(exc)
    assert msg.startswith("control_rate = 1e+308") and msg.endswith(" (run 2)"), msg


def test_no_starts_give_empty_results_with_every_key():
    r = simulate_many(np.empty((0, 6)), 1.0)
    assert set(r) == set(METRIC_KEYS)
    assert r["final_state"].shape == (0, 6)
    assert all(len(v) == 0 for v in r.values())
    assert r["success"].dtype == bool and r["maneuvers"].dtype == np.int64
    again = simulate_many([], 1.0, trajectories=2)
    assert again["states"].shape[0] == 0 and again["states"].shape[2] == 6
    generic = simulate_many_plant(np.empty((0, 4)), 1.0, plant="pendubot", controller="lqr")
    assert generic["final_state"].shape == (0, 4) and generic["max_abs_u"].shape == (0, 1)


def test_too_many_starts_are_refused_before_their_arrays_are_made():
    """Ten million starts (a broadcast view: no memory of their own) need ~2 kB each of
    configuration and metrics, 20 GB: refused naming the most that fit, not a MemoryError."""
    many = np.broadcast_to(np.asarray(dipc.PAPER_START), (10**7, 6))
    with pytest.raises(dipc.DipcError) as exc:
        simulate_many(many, 0.01)
    msg = _one_line(exc)
    assert msg.startswith("initial_states = 10000000 runs: must be at most ")
    most = int(msg.split("at most ")[1].split()[0])
    assert 10**5 < most < 10**7          # the 100,000-run batch of test_fast_path fits


def test_a_list_of_plant_names_is_refused_in_one_line():
    starts = np.zeros((2, 4))           # pendubot states, as the caller meant
    with pytest.raises(dipc.DipcError) as exc:
        simulate_many(starts, 1.0, plant=["pendubot", "triple"])
    msg = _one_line(exc)
    assert msg.startswith("plant = ['pendubot', 'triple']") and "one registry name" in msg


@pytest.mark.parametrize("kw, field", [
    ({"u1_max": -1.0}, "u1_max"),
    ({"u2_max": [1.0, math.nan, 2.0]}, "u2_max"),
    ({"th1_limits": (2.0, 1.0)}, "th1_limits"),
    ({"seed": -1}, "seed"),
    ({"trajectories": 0}, "trajectories"),
])
def test_the_faces_own_names_are_named_in_their_errors(kw, field):
    """The face's 0.1 names keep their own messages (checked before the generic settings they
    become: u_max, joint_limits)."""
    with pytest.raises(dipc.DipcError) as exc:
        simulate_many(STARTS, 0.01, **kw)
    assert _one_line(exc).startswith(field + " = ")


def test_a_run_stops_at_its_joint_limits_whatever_run_0_sets():
    """Run 0 without joint limits, run 1 with joint 1 bounded to (−π/2 − 0.1, −π/2 + 0.1)
    about the hanging start: the swing-up leaves that band, so run 1 stops there, with the
    joint's reason, at |θ1 + π/2| > 0.1 (the batch read every run's limit kinds off run 0's)."""
    s0 = np.array([0.0, 0.0, -math.pi / 2, 0.0, 0.0, 0.0])
    band = (-math.pi / 2 - 0.1, -math.pi / 2 + 0.1)
    r = simulate_many_plant(np.tile(s0, (2, 1)), 3.0, plant="dipc", controller="albahkali",
                            joint_limits=[{}, {"joint1": band}], trajectories=1)
    assert list(r["stop_reason"]) == ["duration", "joint1_limit"]
    n = int(np.sum(np.isfinite(r["t"][1])))
    th1 = r["states"][1, :n, 2]
    assert np.all(np.abs(th1[:-1] + math.pi / 2) <= 0.1) and abs(th1[-1] + math.pi / 2) > 0.1


def test_a_profile_of_another_plant_is_named_as_such():
    """The hardening issue's item 12: profile="realistic" on the pendubot said "rail = 0.3: must
    be inf" (a key of the DIPC's box); it is a DIPC profile, and the message says so."""
    with pytest.raises(dipc.ConfigError) as info:
        dipc.simulate_many(np.zeros((1, 4)), duration=0.1, plant="pendubot", profile="realistic")
    msg = str(info.value)
    assert msg.startswith("profile = 'realistic': must be a profile of the pendubot (")
    assert "it is a profile of the dipc" in msg and "\n" not in msg


def test_the_face_passes_another_plants_model_and_profile_to_the_generic_batch(monkeypatch):
    # a pendubot batch through the paper's face: the model given as ``params`` and the dfki
    # box's rules (500 Hz, |τ1| ≤ 6 N·m) and its controller's settings reach the generic batch
    # (the face dropped ``params`` and crashed on a plant box's [sim] keys before)
    from dipc.boxes import load
    from dipc.sim import runs

    seen = {}
    monkeypatch.setattr(runs, "simulate_many_plant", lambda x0, d, **kw: seen.update(kw) or {})
    P = dipc.plant("pendubot").presets["dfki_c1_model_1_0"]
    simulate_many([[0.0, 0.0, 0.0, 0.0]], 1.0, plant="pendubot", params=P, profile="dfki")
    box = load("dfki")
    assert seen["params"] is P
    assert seen["controller"] == box.controller
    assert seen["control_rate"] == box.sim["control_rate"] and seen["u_max"] == (box.sim["u1_max"],)
    assert all(seen[k] == v for k, v in box.settings.items())
    # another controller on that box: the box's rules, not its controller's settings
    seen.clear()
    simulate_many([[0.0, 0.0, 0.0, 0.0]], 1.0, plant="pendubot", controller="lqr", profile="dfki")
    assert seen["params"] is None and seen["controller"] == "lqr" and seen["u_max"] == (6.0,)
    assert not set(box.settings) & set(seen)
