"""Region of attraction: the compiled LQR batch equals dipc.simulate with an LQRController, the
ellipsoid samples lie on / inside eᵀPe = c, and the bisection study is seeded and resumable."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import dipc
from dipc.control import lqr_design
from dipc.model import UPRIGHT
from dipc.studies import InlineExecutor, lqr_batch, run_study
from dipc.studies.roa import ellipsoid_directions
from dipc.studies.spec import parse_study
from dipc.studies.store import tables_equal

ROA = """\
[study]
name = "roa-tiny"
kind = "roa"
duration = 2.0
seed = 5

[roa]
samples_on = 24
samples_inside = 8
level_min = 0.05
level_max = 50.0
rel_tol = 0.25

[[roa.variant]]
name = "continuous"
lqr_design = "continuous"

[[roa.variant]]
name = "discrete, limited"
u1_max = 22.3
u2_max = 6.35
"""


@pytest.mark.parametrize("design, limits", [(None, (math.inf, math.inf)), (1000.0, (22.3, 6.35))])
def test_lqr_batch_equals_simulate_with_lqr_controller(design, limits):
    K, P = lqr_design(dipc.PAPER, control_rate=design)
    starts = np.array([UPRIGHT + [0.02, 0.1, 0.05, -0.2, -0.08, 0.3],
                       UPRIGHT + [-0.05, 0.0, -0.1, 0.5, 0.15, -0.5]])
    res = lqr_batch(dipc.PAPER, K, P, starts, 0.6, u1_max=limits[0], u2_max=limits[1],
                    done_level=0.0, abort_level=math.inf)
    ctrl = dipc.LQRController(dipc.PAPER, control_rate=design)
    cfg = dipc.SimConfig(u1_max=limits[0], u2_max=limits[1])
    for i, s in enumerate(starts):
        tr = dipc.simulate(dipc.PAPER, ctrl, s, 0.6, config=cfg, engine="python")
        np.testing.assert_allclose(res["final_state"][i], tr.states[-1], rtol=0, atol=1e-12)
        v = [ctrl_v(P, row) for row in tr.states]
        assert res["v_max"][i] == pytest.approx(max(v), rel=1e-12)
    assert res["t_end"][0] == pytest.approx(0.6)


def ctrl_v(P, s):
    e = np.array(s) - UPRIGHT
    e[2] = math.remainder(e[2], 2 * math.pi)
    e[4] = math.remainder(e[4], 2 * math.pi)
    return float(e @ P @ e)


def test_ellipsoid_samples_lie_on_and_inside_the_level_set():
    _, P = lqr_design(dipc.PAPER)
    e, kinds = ellipsoid_directions(P, 50, 30, np.random.default_rng(0))
    v = np.einsum("ij,jk,ik->i", e, P, e)
    np.testing.assert_allclose(v[kinds == "on"], 1.0, rtol=1e-12)
    assert np.all(v[kinds == "inside"] <= 1.0 + 1e-12) and np.all(v[kinds == "inside"] > 0)


def test_small_perturbations_converge_and_large_ones_do_not():
    K, P = lqr_design(dipc.PAPER)
    e, _ = ellipsoid_directions(P, 20, 0, np.random.default_rng(1))
    small = lqr_batch(dipc.PAPER, K, P, UPRIGHT + 0.01 * e, 3.0)
    assert small["converged"].all()
    big = lqr_batch(dipc.PAPER, K, P, UPRIGHT + 30.0 * e, 3.0, u1_max=5.0, u2_max=1.0)
    assert not big["converged"].all()


def test_roa_bisection_is_seeded_and_resumable(tmp_path):
    spec = parse_study(ROA, "roa.toml")
    a = run_study(spec, tmp_path / "a", InlineExecutor(), report=True)
    levels = a.summary["roa"]
    for name in ("continuous", "discrete, limited"):
        d = levels[name]
        assert d["steps"] >= 3
        lo, hi = d["confirmed_level"], d["failed_level"]
        assert 0.05 <= lo < 50.0 and hi is not None and lo < hi <= lo * 1.25 + 1e-12
        # the confirmed level passed every sample; the failed one did not
        hist = {h["level"]: h for h in d["history"]}
        assert hist[lo]["confirmed"] and not hist[hi]["confirmed"]
    t = a.table
    assert t.num_rows == sum(d["steps"] for d in levels.values()) * 32
    assert {"variant", "level", "kind", "e_th1", "success", "v_max"} <= set(t.column_names)
    assert (tmp_path / "a" / "report.md").is_file()
    assert (tmp_path / "a" / "figures" / "roa_levels.png").is_file()
    # resume: drop the last part of a variant; only that level runs again
    parts = sorted((tmp_path / "a" / "parts").glob("roa-01-*.parquet"))
    parts[-1].unlink()
    (tmp_path / "a" / "results.parquet").unlink()
    b = run_study(spec, tmp_path / "a", InlineExecutor(), report=False)
    assert b.computed == 32
    assert b.summary["roa"] == levels
    assert tables_equal(b.table, t)
    assert json.loads((tmp_path / "a" / "roa.json").read_text())["continuous"] == levels["continuous"]
    # a fresh folder gives the same levels (seeded)
    c = run_study(spec, tmp_path / "c", InlineExecutor(), report=False)
    assert c.summary["roa"] == levels


def test_roa_spec_errors():
    with pytest.raises(dipc.ConfigError, match=r"roa.variant\[0\].lqr_desing.*did you mean 'lqr_design'"):
        parse_study(ROA.replace('lqr_design = "continuous"', 'lqr_desing = "continuous"'))
    with pytest.raises(dipc.ConfigError, match="roa.level_max"):
        parse_study(ROA.replace("level_max = 50.0", "level_max = 0.01"))
    with pytest.raises(dipc.ConfigError, match="absent in a study of kind 'roa'"):
        parse_study(ROA + "\n[[sweep]]\nk1 = [1.0]\n")
