"""The reproduction report's statistics: what they count is what they claim to count."""

from __future__ import annotations

import math

import numpy as np

import dipc
from dipc import report
from dipc.trajectory import Trajectory


def _synthetic(n, impulses, names=("hold", "brake")):
    """n samples of |u| = 1 with impulses (mode brake, |u| = 100) at the given samples."""
    u = np.ones((n, 2))
    modes = np.zeros(n, dtype=np.int64)
    for i in impulses:
        u[i] = 100.0
        modes[i] = 1
    return Trajectory(t=np.arange(n) * 1e-3, states=np.zeros((n, 6)), inputs=u, modes=modes,
                      mode_names=names)


def test_thinned_record_counts_the_phases_that_miss_every_impulse():
    tr = _synthetic(100, [3, 13, 27])                 # residues mod 10: 3, 3, 7
    assert list(report.stop_impulses(tr)) == [3, 13, 27]
    peaks, note, frac = report._decimated_peaks(tr, 10)
    assert frac == 0.8                                 # phases 3 and 7 see an impulse
    assert peaks["max_abs_u1"] == 1.0 and peaks["max_abs_u2"] == 1.0
    assert "8 of 10 sampling phases" in note
    peaks, _, frac = report._decimated_peaks(tr, 1)   # the full record sees them all
    assert frac == 0.0 and math.isnan(peaks["max_abs_u1"])


def test_stop_impulses_are_the_large_samples_of_the_paper_run():
    """In the paper's run every brake sample and the first coast sample stops link 1 at once:
    their torques are several times anything else in the run (the catch included)."""
    tr = report.paper_run()
    imp = report.stop_impulses(tr)
    names = np.asarray(tr.mode_names)[tr.modes]
    assert len(imp) == dipc.metrics.maneuvers(tr)      # one stop per maneuver
    assert names[imp[-1]] == "coast"
    rest = np.ones(len(tr), dtype=bool)
    rest[imp] = False
    u2 = np.abs(tr.inputs[:, 1])
    assert np.min(u2[imp]) > 3.0 * np.nanmax(u2[rest])
