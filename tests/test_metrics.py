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
