"""The DIPC's scalar pieces beside the closed loop: hold-interval integration (the checking
paths of :mod:`dipc.hardware.identify`) and the success test (:mod:`dipc.metrics`, the ROA
study). The loop itself, for every plant and controller and both engines, is :mod:`dipc.loop`
and :mod:`dipc.sim.python_engine`.
"""

from __future__ import annotations

from .. import _control_core as cc
from .. import _physics as ph
from .._util.jit import njit
from .._util.scalar import FAST, INLINE
from ..core.plant import REASONS  # noqa: F401  (REASONS re-exported)
from ..plants import TOL_POS, TOL_RATE  # the success tolerances of the DIPC's state space

# stop reasons (codes of dipc.core.plant.REASONS)
R_DURATION, R_NON_FINITE = 0, 1

# success tolerances (docs/decisions.md, Metrics): within 0.01 rad and 0.01 m of the upright,
# rates below 0.05/s
TOL_ANGLE = TOL_X = TOL_POS


@njit(**FAST)
def integrate_hold(p, x, xd, th1, th1d, th2, th2d, u1, u2, h, n):
    """Advance the plant by ``n`` RK4 steps of length ``h`` with the inputs held (ZOH).

    ``p`` (array or tuple) is taken as a tuple of floats once, so the RK4 steps run on
    registers, with no reference counting of an array in the inner loop.
    """
    pt = ph.param_tuple(p)
    for _ in range(n):
        x, xd, th1, th1d, th2, th2d = ph.rk4_step(pt, x, xd, th1, th1d, th2, th2d, u1, u2, h)
    return x, xd, th1, th1d, th2, th2d


@njit(**INLINE)
def is_balanced(x, xd, th1, th1d, th2, th2d):
    """Balanced at the upright: |x|, wrapped angle errors and all rates within the tolerances."""
    return (abs(x) <= TOL_X and abs(ph.wrap_angle(th1 - cc.HALF_PI)) <= TOL_ANGLE
            and abs(ph.wrap_angle(th2)) <= TOL_ANGLE and abs(xd) <= TOL_RATE
            and abs(th1d) <= TOL_RATE and abs(th2d) <= TOL_RATE)


@njit(**FAST)
def settled_from(states):
    """Index of the first row from which every row to the end is balanced (:func:`is_balanced`):
    0 if all are, ``len(states)`` if the last one is not. One compiled pass over an (n, 6)
    array, for :func:`dipc.metrics.settling_time`."""
    i = states.shape[0]
    while i > 0 and is_balanced(states[i - 1, 0], states[i - 1, 1], states[i - 1, 2],
                                states[i - 1, 3], states[i - 1, 4], states[i - 1, 5]):
        i -= 1
    return i
