"""The ``impulse`` controller's step face for one plant, as a template.

Rendered by :func:`dipc.controllers.impulse.step_face` for each plant (kernel module) and
number of inputs: the ``BINDINGS`` block becomes imports of the plant's kernels, the marked
return gives one item per input. The step asks the plant for M, h (``mass_bias``), the passive
link's energy now and after an impulsive stop (``energy``: G4, G5), and one RK4 prediction for
the held-input correction, and hands them to the generic kernel
(:func:`dipc.controllers._impulse_kernels.core`). Written once for every plant: a kernel
taking another kernel as an argument is never served from numba's cache, so the plant's
kernels are bound here by import instead.
"""

from dipc._util.jit import njit
from dipc._util.scalar import FAST, INLINE
from dipc.controllers._impulse_kernels import (
    C_DT,
    C_RATE_FILTER,
    core,
    fill,
    filter_rates,
    limit_inputs,
    shape_inputs,
    stopped_state,
    zoh_fix,
)

# BINDINGS
from dipc.plants.generated.triple import (
    energy,
    input_tuple,
    mass_bias,
    param_tuple,
    rk4_step,
    state_tuple,
)

# END BINDINGS


@njit(**INLINE)
def passive_energy(pt, p0t, y):
    """E_n: the energy of the model less that of the model without the passive link (G5)."""
    e, e0 = energy(pt, y), energy(p0t, y)
    return (e[0] + e[1]) - (e0[0] + e0[1])


@njit(**FAST)
def step(t, y, mem, p, p0, cfg, roles, catch, work):
    """One sample on this plant: the rates filtered (``rate_filter``), M, h and E_n now and
    after a stop, the generic swing-up, the held-input correction, the known limits."""
    pt, p0t = param_tuple(p), param_tuple(p0)
    M, hv, acc, u, ys = work
    act = roles[1]
    if cfg[C_RATE_FILTER] > 0.0:
        filter_rates(cfg, mem, y, ys)
        y = state_tuple(ys)
    fill(mass_bias(pt, y), M, hv)
    en = passive_energy(pt, p0t, y)
    stopped_state(cfg, y, M, ys)
    en_stop = passive_energy(pt, p0t, state_tuple(ys))
    if core(t, y, mem, cfg, roles, catch, work, en, en_stop):
        s1 = rk4_step(pt, y, input_tuple(u), cfg[C_DT])
        zoh_fix(cfg, y, s1, M, act, acc, u)
    limit_inputs(cfg, M, hv, act, acc, u)
    shape_inputs(cfg, mem, u)
    return (u[0], u[1], u[2])  # OUTPUTS
