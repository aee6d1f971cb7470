"""The rig's per-sample stages of one plant, as a template: rendered per plant (its kernels'
modules), compiled once and called, not inlined, by every controller's rig loop on that plant.

This file is not imported to run anything: :func:`dipc.loop._rig.rig_stages` replaces the
``BINDINGS`` block with imports of the plant's kernels, writes the text to a module of its own in
the loop cache and imports it. The estimator (its model's RK4 twice: the observer's step and the
predictor), the computation delay, the actuators and the friction integrator are most of a rig
loop's compile: inlined into each (plant, controller) loop they were compiled again for every
controller on the plant. The ideal loop (the template's ``RIG_PATH = False``) never calls them.
"""

from dipc._util.jit import njit
from dipc._util.scalar import FAST
from dipc.loop._estimator import _command, estimate
from dipc.loop._stages import add_work, disturb, drive, encoders, held
from dipc.sim.rig import RC_DC, RC_DM, RC_FRICTION, RC_QUANT

# BINDINGS
from dipc.plants.dipc.kernels import input_tuple, rk4_step, rk4_step_friction, state_tuple
# END BINDINGS


@njit(**FAST)
def rig_measure(k, y, yest, rc, em, pte, ubuf):
    """The rig's side of the measurement: each position of ``y`` rounded to its encoder's count,
    then the rig's estimator's state from it (``pte`` its model), a tuple (also in ``yest``)."""
    if rc[RC_QUANT] > 0.0:
        encoders(y, rc, y.shape[0] // 2)
    estimate(k, y, yest, rc, em, pte, ubuf, rk4_step, state_tuple, input_tuple)
    return state_tuple(yest)


@njit(**FAST)
def rig_actuate(k, s, dyn, act, rc, em, bufs, unoise, u_max, dist):
    """Actuate and integrate through the rig: the command of ``compute_delay`` samples ago
    through the actuators (lag, noise) at every RK4 substep, plus the external torques
    ``dist`` (:func:`~dipc.loop._stages.disturb`), with the rig's friction; (state, the
    actuators' work over the sample: their torques', not the external ones'). ``bufs`` = (the
    delayed command, the lagged and the applied inputs, the disturbed ones)."""
    ubuf, ul, ua, ud = bufs
    pt, ft, h, substeps = dyn
    n = len(s)
    nq = n // 2
    dcomp = int(rc[RC_DC])
    _command(em, 2 + n + nq, k - dcomp, int(rc[RC_DM]) + dcomp + 1, ubuf)
    rubbing = rc[RC_FRICTION] > 0.0
    w = 0.0
    for _ in range(substeps):
        drive(k, ubuf, ul, ua, u_max, unoise, rc, nq)
        ut = input_tuple(ua)
        up = disturb(k, ut, dist, ud, input_tuple)
        before = s
        if rubbing:
            s = rk4_step_friction(pt, s, up, ft, h)
        else:
            s = rk4_step(pt, s, up, h)
        w = add_work(w, ut, s, before, act)
    held((rc, em, ubuf, ul, ua, ud, unoise, u_max, dist))
    return s, w
