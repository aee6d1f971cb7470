"""benchmarks/impulse_pendubot.py (issue 22): its variants and search candidates are settings the
controller accepts on the dfki box, and its pick replaces the box's settings only by a row
that dominates them in score and robustness v2."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from dipc.boxes import load
from dipc.controllers.impulse import ImpulseSettings

PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "impulse_pendubot.py"


@pytest.fixture(scope="module")
def mod():
    spec = importlib.util.spec_from_file_location("impulse_pendubot", PATH)
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    return m


def test_variants_and_candidates_are_settings_the_controller_accepts(mod):
    """Every named variant, 200 seeded draws and their ±10 % neighbours build ImpulseSettings
    over the box's settings (a misspelled setting or a value out of its range is refused), and
    the neighbours stay inside the search space's ranges."""
    box = dict(load("dfki").settings)
    for v in mod.VARIANTS.values():
        ImpulseSettings(**{**box, **v})
    rng = np.random.default_rng(5)
    for _ in range(200):
        c = mod.draw(rng)
        n = mod.perturb(rng, c)
        for cand in (c, n):
            ImpulseSettings(**{**box, **cand})
        for k, space in mod.SPACE.items():
            if isinstance(space, list):
                assert n[k] in space
            else:
                assert space[0] <= n[k] <= space[1], (k, n[k])
                assert abs(n[k] / c[k] - 1) <= 0.1 + 1e-12 or n[k] in space[:2]


def test_pick_keeps_the_box_unless_a_row_dominates_it(mod):
    """Pareto dominance against the box, then the nearest the target on the worse side: a row
    with a higher score and a lower robustness, or the box's own numbers, change nothing; of
    two dominating rows the one with the larger min(score/0.45, robustness/0.85) wins."""
    box = {"name": "box", "score": 0.35, "robustness": 0.82}
    trade = {"name": "trade", "score": 0.40, "robustness": 0.80}
    same = {"name": "same", "score": 0.35, "robustness": 0.82}
    assert mod.pick([trade, same], box) is box
    a = {"name": "a", "score": 0.36, "robustness": 0.90}    # min(0.800, 1.059) = 0.800
    b = {"name": "b", "score": 0.38, "robustness": 0.83}    # min(0.844, 0.976) = 0.844
    assert mod.pick([trade, a, b], box) is b
    assert mod.objective(0.45, 0.85) == 1.0


def test_robustness_to_is_the_mean_of_six_or_an_upper_bound_below_the_need(mod):
    """robustness v2 is the mean of its six sub-scores (dfki's ``benchmark_scores``): checked
    sweep by sweep, a row is dropped only once the sub-scores so far plus 1 for every sweep
    still to run average below the need (that bound is never below the true mean), and a
    complete row's score is the plain mean. Fake sub-scores: delay 0.05 (the bound 5.05/6 is
    below 0.85 at once), and SHAPED_CANDIDATE's six as the docs give them (mean 5.22/6)."""
    ran = []

    def fake(sub):
        def run(s):
            ran.append(s)
            return {s: sub[s]}
        return run

    low = dict.fromkeys(mod.dfki.SWEEPS, 1.0) | {"delay": 0.05}
    r = mod.robustness_to({}, 0.85, run=fake(low))
    assert r["dropped"] and ran == ["delay"] and r["score"] == pytest.approx(5.05 / 6)
    ran.clear()
    docs = {"model_parameters": 0.76, "velocity_noise": 0.81, "torque_noise": 1.0,
            "torque_response": 0.95, "delay": 0.76, "perturbations": 0.94}
    r = mod.robustness_to({}, 0.85, run=fake(docs))
    assert not r["dropped"] and sorted(ran) == sorted(mod.dfki.SWEEPS)
    assert r["score"] == pytest.approx(5.22 / 6)
    ran.clear()
    # need 0.88: the bound after delay, torque response, perturbations, model, velocity noise
    # is (0.76 + 0.95 + 0.94 + 0.76 + 0.81 + 1)/6 = 0.87 < 0.88, so torque noise never runs
    r = mod.robustness_to({}, 0.88, run=fake(docs))
    assert r["dropped"] and "torque_noise" not in ran and len(ran) == 5
    assert r["score"] == pytest.approx(5.22 / 6)


def test_named_shaped_rows_and_their_neighbours_are_settings_the_controller_accepts(mod):
    """The shaped rows the docs name (the search's anchors and its two rows at the target)
    build ImpulseSettings over the box's settings, shaped (profile quintic, no slew); their
    ±20 % neighbours (shaped_v2's) stay inside the shaped search space's ranges."""
    box = dict(load("dfki").settings)
    named = {**mod.SHAPED_ANCHORS, "SHAPED_V2": mod.SHAPED_V2, "SHAPED_V2_ALT": mod.SHAPED_V2_ALT}
    rng = np.random.default_rng(6)
    space = mod.SPACE
    mod.SPACE = mod.SHAPED_SPACE
    try:
        for c in named.values():
            s = ImpulseSettings(**{**box, **c})
            assert s.profile == "quintic" and s.slew == 0.0
            for _ in range(20):
                n = mod.perturb(rng, c, 0.2)
                ImpulseSettings(**{**box, **n})
                for k, (lo, hi, *_) in ((k, v) for k, v in mod.SHAPED_SPACE.items()
                                        if not isinstance(v, list) and k in c):
                    assert lo <= n[k] <= hi, (k, n[k])
    finally:
        mod.SPACE = space
