"""The paper's supervisor (Sec. V) in the controller contract's compiled form.

Packed configuration: the model's parameters (``dipc.params.PARAM_FIELDS``), the supervisor's
configuration array (``dipc.controllers.albahkali._core`` C_*), the LQR gain K (2×6) and cost matrix P (6×6),
laid out by :data:`LAYOUT`. Memory: the supervisor's state array (S_*), mode in ``S_MODE``.
"""

import functools
import math
from pathlib import Path

import numpy as np

from dipc._util.jit import njit
from dipc._util.scalar import FAST
from dipc.controllers.albahkali import _core as cc
from dipc.core.controller import CompiledController
from dipc.core.layout import Layout
from dipc.params import PARAM_FIELDS

#: the packed configuration: named blocks instead of hand-numbered offsets
LAYOUT = Layout(("params", len(PARAM_FIELDS)), ("cfg", cc.N_CFG), ("K", 12), ("P", 36))
_P0, _P1 = LAYOUT.span("params")
_C0, _C1 = LAYOUT.span("cfg")
_K0, _K1 = LAYOUT.span("K")
_Q0, _Q1 = LAYOUT.span("P")


@njit(**FAST)
def prepare(c):
    """Views of the packed configuration: (params, cfg, K, P)."""
    return c[_P0:_P1], c[_C0:_C1], c[_K0:_K1].reshape((2, 6)), c[_Q0:_Q1].reshape((6, 6))


@njit(**FAST)
def reset(mem, p, cfg, K, P):
    cc.reset_memory(cfg, mem)


#: the step kernel: the supervisor itself (a wrapper around it would cost the closed loop 1.5x:
#: every call that passes arrays pays their reference counts)
step = cc.supervisor


@functools.cache
def pruned_core():
    """The supervisor's module without the laws of a joint 2 with friction: ``_core.py``
    rendered with ``FRICTION_LAWS = False`` into the loop cache (once per process). Their code
    is 6 of the 23 s the first run's supervisor compiles (docs/decisions.md)."""
    from dipc import _render

    flag = "\nFRICTION_LAWS = True\n"
    name, text = _render.render(Path(cc.__file__), [], {flag: flag.replace("True", "False")},
                                "dipc_albahkali_core_pruned", [cc.__name__])
    return _render.load_rendered(name, text)


def step_for(cfg):
    """The step kernel that runs a configuration array: :data:`step` when it asks for a law of a
    joint 2 with friction (:func:`_core.uses_friction_laws`), else the pruned one's."""
    return step if cc.uses_friction_laws(cfg) else pruned_core().supervisor


def compiled_supervisor(p, cfg, K, P, memory):
    """The CompiledController of the supervisor (mode in S_MODE, caught in BALANCE; configuration
    packed by :data:`LAYOUT`; its memory slots as metrics, the catch time comes from the loop):
    the pruned step where the configuration leaves the friction laws off (:func:`step_for`), the
    full one for a batch whose rows differ."""
    packed = np.concatenate([np.asarray(p, dtype=float), cfg, np.ravel(K), np.ravel(P)])
    return CompiledController(prepare, reset, step_for(cfg), packed, memory, mode_slot=cc.S_MODE,
                              catch_mode=cc.BALANCE, full=step,
                              metrics={"t_pump_end": cc.S_T_PUMP_END, "maneuvers": cc.S_MANEUVERS,
                                       "drains": cc.S_DRAINS, "n_lost": cc.S_N_LOST})


# ---- the supervisor's LQR catch alone, watched by its cost-to-go (the ROA study) -------------
#: memory of the watched catch: the largest and the last cost-to-go, and the stop flag
W_VMAX, W_VEND, W_STOP = range(3)


@njit(**FAST)
def watch_prepare(c):
    """(K (2×6), P (6×6), (done level, abort level)) from [K, P, done, abort]."""
    return c[0:12].reshape((2, 6)), c[12:48].reshape((6, 6)), c[48:50]


@njit(**FAST)
def watch_reset(mem, K, P, levels):
    mem[W_VMAX] = -math.inf
    mem[W_VEND] = math.nan
    mem[W_STOP] = 0.0


@njit(**FAST)
def watch_step(t, y, mem, K, P, levels):
    """u = −K·e (:func:`dipc.controllers.albahkali._core.lqr_inputs`), while V = eᵀPe is recorded; the run
    ends (stop flag) once V ≤ the done level (deep in the linear region) or V > the abort level
    (fallen, or the cart runs away)."""
    x, xd, th1, th1d, th2, th2d = y
    v = cc.cost_to_go(P, x, xd, th1, th1d, th2, th2d)
    if v > mem[W_VMAX]:
        mem[W_VMAX] = v
    mem[W_VEND] = v
    if v <= levels[0] or v > levels[1]:
        mem[W_STOP] = 1.0
    return cc.lqr_inputs(K, x, xd, th1, th1d, th2, th2d)


def compiled_watch(K, P, done_level: float, abort_level: float):
    """The CompiledController of the watched catch (metrics ``v_max``, ``v_end``)."""
    cfg = np.concatenate([np.ravel(K), np.ravel(P), [done_level, abort_level]])
    return CompiledController(watch_prepare, watch_reset, watch_step, cfg, np.zeros(3),
                              metrics={"v_max": W_VMAX, "v_end": W_VEND}, stop_slot=W_STOP)
