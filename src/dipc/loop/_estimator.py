"""The rig's estimator and delay predictor, compiled: shared by the closed loop and the
real-time step (both templates import these functions, with their plant's kernels as
arguments, which numba inlines).

The settings are the rig configuration array of :meth:`dipc.rig.Rig.config` (``RC_*`` slots,
then the blocks of :func:`dipc.rig.blocks`); the memory ``em`` (:func:`dipc.rig.memory_size`)
holds a flag (0: no sample yet), the estimate of the state at the measurement's time, the last
measured positions and the ring of the last commands, ``D = delay + compute_delay + 1`` rows.
Coordinate c is the state pair (2c, 2c + 1): position, velocity (every plant's layout).
"""

from dipc._util.jit import njit
from dipc._util.scalar import INLINE
from dipc.sim.rig import RC_DC, RC_DM, RC_DT, RC_EST, RC_HEAD, RC_LP, RC_PREDICT, RC_SUB

EST_EXACT, EST_DIFFERENCE, EST_OBSERVER = 0, 1, 2


@njit(**INLINE)
def _command(em, ring, j, D, ubuf):
    """Command j (a sample index; zero before the first) from the ring into ``ubuf``."""
    m = ubuf.shape[0]
    for i in range(m):
        ubuf[i] = em[ring + (j % D) * m + i] if j >= 0 else 0.0


@njit(**INLINE)
def push_command(em, rc, k, u, n):
    """Keep command ``u`` (a tuple) of sample ``k`` in the ring."""
    m = len(u)
    D = int(rc[RC_DM]) + int(rc[RC_DC]) + 1
    base = 2 + n + n // 2 + (k % D) * m
    for i in range(m):
        em[base + i] = u[i]


@njit(**INLINE)
def estimate(k, y, out, rc, em, pt, ubuf, rk4_step, state_tuple, input_tuple):
    """The controller's state at sample ``k`` from the sensors' ``y`` (n entries; only the
    positions are read unless the estimator is ``exact``), written into ``out``.

    ``y`` is of time k − delay. ``difference``: the positions as measured, the velocities
    their differences through the low-pass; ``observer``: the model (``rk4_step`` on the
    parameters ``pt``) carries the last estimate over one sample with the command that acted
    then (sent ``compute_delay`` samples before), and each coordinate's position innovation
    e corrects it, q += α·e, q̇ += (β/dt)·e. With ``predict``, the estimate is carried over the
    delay and the computation delay with the commands already sent (the model's own RK4,
    ``substeps`` steps a sample): the state when this sample's command will start to act.
    """
    n = y.shape[0]
    nq = n // 2
    kind = int(rc[RC_EST])
    dm, dc = int(rc[RC_DM]), int(rc[RC_DC])
    D = dm + dc + 1
    dt = rc[RC_DT]
    sub = int(rc[RC_SUB])
    h = dt / sub
    ring = 2 + n + nq
    if kind == EST_EXACT:
        for j in range(n):
            em[2 + j] = y[j]
    elif em[0] == 0.0:          # the first sample: at rest where the encoders say
        for c in range(nq):
            em[2 + 2 * c] = y[2 * c]
            em[3 + 2 * c] = 0.0
            em[2 + n + c] = y[2 * c]
    elif kind == EST_DIFFERENCE:
        lp = rc[RC_LP]
        for c in range(nq):
            v = (y[2 * c] - em[2 + n + c]) / dt
            em[3 + 2 * c] += lp * (v - em[3 + 2 * c])
            em[2 + 2 * c] = y[2 * c]
            em[2 + n + c] = y[2 * c]
    else:
        _command(em, ring, k - dm - 1 - dc, D, ubuf)
        ut = input_tuple(ubuf)
        z = state_tuple(em[2:2 + n])
        for _ in range(sub):
            z = rk4_step(pt, z, ut, h)
        for c in range(nq):
            e = y[2 * c] - z[2 * c]
            em[2 + 2 * c] = z[2 * c] + rc[RC_HEAD + nq + c] * e
            em[3 + 2 * c] = z[2 * c + 1] + rc[RC_HEAD + 2 * nq + c] / dt * e
    em[0] = 1.0
    if rc[RC_PREDICT] > 0.0 and dm + dc > 0:
        z = state_tuple(em[2:2 + n])
        for q in range(dm + dc):
            _command(em, ring, k - dm + q - dc, D, ubuf)
            ut = input_tuple(ubuf)
            for _ in range(sub):
                z = rk4_step(pt, z, ut, h)
        for j in range(n):
            out[j] = z[j]
    else:
        for j in range(n):
            out[j] = em[2 + j]


@njit(**INLINE)
def no_friction_tuple(a):
    """The friction of a plant without the rig's friction kernels: none."""
    return (0.0,)


@njit(**INLINE)
def no_friction_step(p, s, u, f, h):
    """Never reached: :class:`dipc.rig.Rig` refuses friction on a plant without the kernels."""
    return s
