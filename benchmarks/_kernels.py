"""Compiled loops that only the benchmarks need: the plant under u = −K·e (workload 3).

Nothing here is physics: every step is :func:`dipc._physics.rk4_step` and every input
:func:`dipc._control_core.lqr_inputs`, the kernels the simulator runs. Compiled afresh in each
run (``cache=False``): numba would not notice a change of the package's kernels in a cached
caller that lives in another file.
"""

from __future__ import annotations

import numpy as np

from dipc import _control_core as cc
from dipc import _physics as ph
from dipc._jit import njit
from dipc._util.scalar import FAST


@njit(cache=False, **FAST)
def lqr_runs(p, K, x0, n_steps, h, out_u, out_final):
    """Runs ``x0[i]`` under u = −K·e, one RK4 step of ``h`` per control period, serially.

    ``out_u`` (n, n_steps, 2) receives the inputs (for replaying them open loop elsewhere) or has
    zero rows; ``out_final`` (n, 6) the final states.
    """
    pt = ph.param_tuple(p)
    rec = out_u.shape[1] > 0
    for i in range(x0.shape[0]):
        x, xd, th1, th1d, th2, th2d = x0[i, 0], x0[i, 1], x0[i, 2], x0[i, 3], x0[i, 4], x0[i, 5]
        for k in range(n_steps):
            u1, u2 = cc.lqr_inputs(K, x, xd, th1, th1d, th2, th2d)
            if rec:
                out_u[i, k, 0] = u1
                out_u[i, k, 1] = u2
            x, xd, th1, th1d, th2, th2d = ph.rk4_step(pt, x, xd, th1, th1d, th2, th2d, u1, u2, h)
        out_final[i, 0] = x
        out_final[i, 1] = xd
        out_final[i, 2] = th1
        out_final[i, 3] = th1d
        out_final[i, 4] = th2
        out_final[i, 5] = th2d


def lqr_batch(p, K, x0, n_steps, h, record=False):
    """(final states (n, 6), inputs (n, n_steps, 2) or None) of :func:`lqr_runs`."""
    x0 = np.ascontiguousarray(x0, dtype=np.float64)
    n = x0.shape[0]
    out_u = np.empty((n, n_steps, 2)) if record else np.empty((n, 0, 2))
    out_f = np.empty((n, 6))
    lqr_runs(np.asarray(p, dtype=np.float64), np.ascontiguousarray(K), x0, n_steps, h, out_u, out_f)
    return out_f, (out_u if record else None)


@njit(cache=False, **FAST)
def lqr_lanes(p, K, X, n_steps, h):
    """The runs of :func:`lqr_runs` advanced together: ``X`` (6, n) holds one state per column
    (structure of arrays); each period computes every run's input and RK4 step in one loop over
    the runs, which LLVM vectorizes (the branch-free :func:`dipc._physics.rk4_step_direct`).
    ``X`` is advanced in place."""
    pt = ph.param_tuple(p)
    n = X.shape[1]
    x, xd, th1, th1d, th2, th2d = X[0], X[1], X[2], X[3], X[4], X[5]
    for _ in range(n_steps):
        for i in range(n):
            u1, u2 = cc.lqr_inputs(K, x[i], xd[i], th1[i], th1d[i], th2[i], th2d[i])
            (x[i], xd[i], th1[i], th1d[i], th2[i],
             th2d[i]) = ph.rk4_step_direct(pt, x[i], xd[i], th1[i], th1d[i], th2[i], th2d[i],
                                           u1, u2, h)


def lqr_batch_lanes(p, K, x0, n_steps, h):
    """Final states (n, 6) of :func:`lqr_lanes` from the rows of ``x0``."""
    X = np.ascontiguousarray(np.asarray(x0, dtype=np.float64).T)
    lqr_lanes(np.asarray(p, dtype=np.float64), np.ascontiguousarray(K), X, n_steps, h)
    return X.T.copy()
