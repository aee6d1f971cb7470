"""dipc.metrics on records whose answer is known by hand."""

from __future__ import annotations

import math

import numpy as np

from dipc import metrics
from dipc.trajectory import Trajectory


def _ending_at(state):
    s = np.zeros((2, 6))
    s[-1] = state
    return Trajectory(t=np.array([0.0, 1.0]), states=s, inputs=np.zeros((2, 2)),
                      modes=np.zeros(2, dtype=np.int64), mode_names=("open_loop",),
                      scenario={}, stop_reason="duration")


def test_final_error_is_the_state_from_the_upright_with_angles_in_minus_pi_to_pi():
    """θ1 − π/2 and θ2 wrapped into (−π, π] (whole turns dropped, −π given as π, as the
    simulator's wrap_angle does); x and the rates unchanged; the record left as it was."""
    traj = _ending_at([0.2, -0.1, math.pi / 2 + 4 * math.pi + 0.1, 0.3, -math.pi, -0.4])
    e = metrics.final_error(traj)
    np.testing.assert_allclose(e, [0.2, -0.1, 0.1, 0.3, math.pi, -0.4], atol=1e-12)
    assert e[4] == math.pi
    assert traj.states[-1, 4] == -math.pi
    e = metrics.final_error(_ending_at([0.0, 0.0, math.pi / 2 - 2 * math.pi - 3.0, 0.0, 7.0, 0.0]))
    np.testing.assert_allclose(e[[2, 4]], [-3.0, 7.0 - 2 * math.pi], atol=1e-12)


def test_the_readers_of_the_modes_name_a_code_without_a_name_init():
    """The record's rule (``mode_label``): code -1 (before the first mode) and a code past the
    names are "init", the same in metrics.mode_segments and the plots' mode_intervals (the
    segments raised IndexError on a code past the names, which the plots drew as init)."""
    from dipc.plot import mode_intervals

    traj = Trajectory(t=np.arange(5.0), states=np.zeros((5, 6)), inputs=np.zeros((5, 2)),
                      modes=np.array([-1, 0, 0, 3, 3]), mode_names=("hold", "brake"),
                      scenario={}, stop_reason="duration")
    assert metrics.mode_segments(traj) == [("init", 0, 1), ("hold", 1, 3), ("init", 3, 5)]
    assert mode_intervals(traj) == [(0.0, 1.0, "init"), (1.0, 3.0, "hold"), (3.0, 4.0, "init")]
