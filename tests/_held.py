"""A constant command on a plant as the generic LQR with no gain: u = u* − 0·e, exactly u*.

The pendubot's tests that need constant torques (the rig's actuators, the disturbances, dfki's
pulses) run it so that their loops, ideal and through the rig, are the generic LQR's, which
other test files compile anyway (test_dfki's actuator sweeps and kicks, test_architecture's
balance on the batch path), not the constant controller's for these tests alone.
"""

from __future__ import annotations

import numpy as np

from dipc.controllers.lqr import LQR


def held(pl, u):
    """The controller that commands ``u`` (one number per input of ``pl``) at every sample."""
    n, m = pl.n_state, pl.n_input
    return LQR(pl, u_eq=tuple(u), gain=(np.zeros((m, n)), np.zeros((n, n))))
