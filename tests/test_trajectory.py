"""The record of a run: NPZ round trip, overwrite protection, CSV export.

Truth: the arrays and metadata of the Trajectory that was saved (bit equality), and the CSV
parsed back by the standard library's csv module.
"""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

import dipc
from dipc import control

P = dipc.PAPER
HEADER = ["t", "x", "xd", "th1", "th1d", "th2", "th2d", "u1", "u2", "mode"]


@pytest.fixture(scope="module")
def swingup():
    return dipc.simulate(P, dipc.SwingUpController(P), dipc.PAPER_START, 2.0)


@pytest.fixture(scope="module")
def stopped():
    """A run that ends on a limit: NaN inputs in its last row and a 'stop' event."""
    return dipc.simulate(P, control.ConstantInput(3.0, 0.0), dipc.PAPER_START, 2.0,
                         dipc.SimConfig(rail=0.05))


def _assert_same(a, b):
    for name in ("t", "states", "inputs", "modes"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape, name
        # bit-equal, NaN included
        assert np.array_equal(x.view(np.uint8), y.view(np.uint8)), name
    assert tuple(a.mode_names) == tuple(b.mode_names)
    assert a.stop_reason == b.stop_reason
    assert a.scenario == b.scenario
    assert len(a.events) == len(b.events)
    for e, f in zip(a.events, b.events, strict=True):
        assert e.time == f.time and e.name == f.name and e.data == f.data


@pytest.mark.parametrize("which", ["swingup", "stopped"])
def test_npz_round_trip_is_exact(which, request, tmp_path):
    tr = request.getfixturevalue(which)
    path = tr.save(tmp_path / "run.npz")
    back = dipc.Trajectory.load(path)
    _assert_same(tr, back)
    assert len(back.mode_switches()) == len(tr.mode_switches()) > 0
    if which == "stopped":
        assert back.stop_reason == "rail_limit" and back.events_named("stop")
        assert np.all(np.isnan(back.inputs[-1]))


def test_npz_refuses_to_overwrite(swingup, tmp_path):
    path = swingup.save(tmp_path / "run.npz")
    before = path.read_bytes()
    short = dipc.simulate(P, control.ConstantInput(), dipc.PAPER_START, 0.01)
    with pytest.raises(dipc.DipcError, match="path"):
        short.save(path)
    assert path.read_bytes() == before                 # untouched
    short.save(path, overwrite=True)
    _assert_same(dipc.Trajectory.load(path), short)


def test_npz_suffix_added(swingup, tmp_path):
    path = swingup.save(tmp_path / "run")
    assert path.name == "run.npz" and path.is_file()


def test_load_refuses_missing_or_foreign_files(tmp_path):
    with pytest.raises(dipc.DipcError, match="trajectory"):
        dipc.Trajectory.load(tmp_path / "none.npz")
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, a=np.arange(3))
    with pytest.raises(dipc.DipcError, match="trajectory"):
        dipc.Trajectory.load(foreign)


def test_load_accepts_every_shape_a_run_can_have(tmp_path):
    """The validation of load (tests/test_outputs.py refuses damaged files) lets through what
    a run can legitimately be: one sample, NaN inputs, the 'init' mode code -1."""
    one = dipc.Trajectory(t=np.zeros(1), states=np.full((1, 6), 0.5),
                          inputs=np.full((1, 2), np.nan), modes=np.array([-1]),
                          mode_names=("balance",), stop_reason="non_finite")
    _assert_same(one, dipc.Trajectory.load(one.save(tmp_path / "one.npz")))


@pytest.mark.parametrize("which", ["swingup", "stopped"])
def test_csv_export(which, request, tmp_path):
    tr = request.getfixturevalue(which)
    path = tr.to_csv(tmp_path / "run.csv")
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == HEADER
    assert len(rows) == len(tr) + 1
    data = rows[1:]
    assert all(len(r) == len(HEADER) for r in data)
    num = np.array([[float(v) for v in r[:9]] for r in data])
    # repr() of a float round-trips: the CSV holds the exact values (NaN as nan)
    assert np.array_equal(num[:, 0], tr.t)
    assert np.array_equal(num[:, 1:7], tr.states, equal_nan=True)
    assert np.array_equal(num[:, 7:9], tr.inputs, equal_nan=True)
    assert [r[9] for r in data] == [tr.mode_names[m] for m in tr.modes]
    if which == "stopped":
        assert math.isnan(num[-1, 7])


def test_csv_refuses_to_overwrite(swingup, tmp_path):
    path = swingup.to_csv(tmp_path / "run.csv")
    before = path.read_bytes()
    with pytest.raises(dipc.DipcError, match="path"):
        swingup.to_csv(path)
    assert path.read_bytes() == before
    swingup.to_csv(path, overwrite=True)
    assert path.read_bytes() == before


def test_trajectory_accessors(swingup):
    assert len(swingup) == 2001
    assert np.array_equal(swingup.final_state, swingup.states[-1])
    fs = swingup.final_state
    fs[0] = 99.0
    assert swingup.states[-1, 0] != 99.0                   # a copy
    assert swingup.mode_at(0) == swingup.mode_names[swingup.modes[0]]
    assert swingup.scenario["initial_state"] == list(dipc.PAPER_START)
    assert swingup.scenario["E2T"] == P.E2T
    assert "Trajectory(2001 samples" in repr(swingup)
