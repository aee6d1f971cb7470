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
