"""The closed loop's run metrics (peaks, peak before the catch, the actuators' work) are the same
whether the loop tracks them sample by sample (a run that records nothing, or every k-th sample)
or reads them off the record after the loop (a run that records every sample): both equal the
same metrics computed here with numpy from the recorded trajectory."""

from __future__ import annotations

import math

import numpy as np
import pytest

import dipc
from dipc import loop


def _runs(plant, params, ctrl, s0, n, dt, substeps, u_max, box):
    """The same run recorded sample by sample, and not recorded (metrics tracked per sample)."""
    out = []
    for record in (True, False):
        ctrl.reset()
        sim = loop.Sim(params, s0, n, dt, substeps, u_max, box, np.zeros((0, plant.n_state)))
        out.append(loop.run(plant, ctrl.compiled(), sim, record=record))
    return out


def _check(plant, rec, bare):
    for key in ("peak_u", "peak_s", "peak_before", "final"):
        np.testing.assert_array_equal(rec[key], bare[key], err_msg=key)
    for key in ("work", "t_end", "t_catch", "reason", "success"):
        assert rec[key] == bare[key] or (math.isnan(rec[key]) and math.isnan(bare[key])), key
    s, u = rec["states"], rec["inputs"]
    np.testing.assert_array_equal(rec["peak_s"], np.max(np.abs(s), axis=0))
    np.testing.assert_array_equal(rec["peak_u"], np.nanmax(np.abs(u), axis=0))
    upto = (int(np.flatnonzero(rec["t"] == rec["t_catch"])[-1]) if math.isfinite(rec["t_catch"])
            else len(s) - 1)
    np.testing.assert_array_equal(rec["peak_before"], np.max(np.abs(s[:upto + 1]), axis=0))
    act = list(plant.actuated)
    work = np.sum(np.abs(u[:-1] * np.diff(s[:, act], axis=0)))
    assert rec["work"] == pytest.approx(work, rel=1e-12)


@pytest.mark.parametrize("rail", [math.inf, 0.02])
def test_dipc_metrics_from_the_record_equal_those_tracked_per_sample(rail):
    pl = dipc.plant("dipc")
    ctrl = dipc.SwingUpController(dipc.PAPER)
    box = pl.box(rail, {"joint1": (-math.inf, math.inf)})
    rec, bare = _runs(pl, dipc.PAPER.as_array(), ctrl, np.array(dipc.PAPER_START), 8000, 1e-3,
                      1, (math.inf, math.inf), box)
    # the paper's run catches (mode BALANCE); with a 2 cm rail it ends at the rail first
    assert (rec["reason"] == 0 and math.isfinite(rec["t_catch"])) if math.isinf(rail) else \
        loop.REASONS[rec["reason"]] == "rail_limit"
    _check(pl, rec, bare)


def test_generated_plant_metrics_from_the_record_equal_those_tracked_per_sample():
    from dipc.controllers.lqr import LQR

    pl = dipc.plant("pendubot")
    ctrl = LQR(pl)
    s0 = np.array(pl.state.target, dtype=float) + np.array([0.05, 0.0, -0.04, 0.1])
    rec, bare = _runs(pl, pl.param_array(), ctrl, s0, 3000, 1e-3, 1, (math.inf,), pl.box())
    assert rec["work"] > 0.0
    _check(pl, rec, bare)
