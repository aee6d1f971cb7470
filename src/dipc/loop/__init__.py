"""The one compiled closed loop, for any plant and any compiled controller.

:func:`run` and :func:`run_batch` run ``_template.py`` rendered for a (plant, controller) pair
(see there) into a module of its own in the loop cache (:func:`dipc._render.render`), whose name
hashes the template, every module of the package and the pair's kernel sources: an edit
anywhere makes a new module instead of loading stale compiled code.
"""

from __future__ import annotations

import importlib
from collections import namedtuple
from functools import partial
from pathlib import Path

import numpy as np

from .._render import ctx_arity, load_rendered, render, where
from .._util.threads import spread
from ..core.plant import REASONS  # noqa: F401  (re-exported: the codes runs report)
from ..rig import RC_ON, blocks, has_friction

_TEMPLATE = Path(__file__).with_name("_template.py")
_by_kernels: dict[tuple, object] = {}


def _bindings(plant_kernels: str, ctrl, extra: str) -> tuple[str, list[str], list[str]]:
    """(the pair's tag, the BINDINGS lines: the plant's, the controller's kernels', the modules
    whose sources the rendered module's name hashes)."""
    parts = [where(ctrl.prepare, "prepare"), where(ctrl.reset, "reset"), where(ctrl.step, "step")]
    lines = [f"from {plant_kernels} import N_INPUT, N_STATE, input_tuple, param_tuple, rk4_step, "
             f"state_tuple{extra}"]
    lines += [f"from {mod} import {name} as {alias}" for (mod, name), alias
              in zip(parts, ("ctrl_prepare", "ctrl_reset", "ctrl_step"), strict=True)]
    tag = f"{plant_kernels.rsplit('.', 1)[-1]}_{parts[2][0].rsplit('.', 1)[-1]}"
    return tag, lines, [plant_kernels, *(m for m, _ in parts)]


def _render(plant_kernels: str, ctrl, rig: bool = False) -> tuple[str, str]:
    """(module name, source) of the loop for a plant kernel module and a CompiledController,
    with the rig's code path or without it (the template's ``RIG_PATH``)."""
    tag, lines, sources = _bindings(plant_kernels, ctrl, ", store_input")
    if has_friction(plant_kernels):
        lines.insert(1, f"from {plant_kernels} import friction_tuple, rk4_step_friction")
    else:   # a plant without the rig's friction kernels (dipc.rig refuses friction for it)
        lines[1:1] = ["from dipc.loop._estimator import no_friction_tuple as friction_tuple",
                      "from dipc.loop._estimator import no_friction_step as rk4_step_friction"]
    # the controller's context, unpacked once before the first sample (see the template)
    n_ctx = ctx_arity(ctrl)
    names = ", ".join(f"ctx{i}" for i in range(n_ctx))
    unpack = f"{names}, = ctrl_prepare(cfg)" if n_ctx else "ctrl_prepare(cfg)"
    replace = {"CTX = ctrl_prepare(cfg)  # noqa: F841 (the rendered loop unpacks it)": unpack,
               "*CTX)": names + ")" if n_ctx else ")",
               "\nRIG_PATH = True\n": f"\nRIG_PATH = {bool(rig)}\n"}
    return render(_TEMPLATE, lines, replace, f"dipc_loop_{tag}{'_rig' if rig else ''}", sources)


def loop_module(plant_kernels: str, ctrl, rig: bool = False):
    """The compiled loop module of a pair, with the rig's code path or without it (rendered,
    written and imported once per process: later calls with the same kernels find it by their
    identity, at no cost). Two modules, so that runs without a rig never compile it."""
    key = (plant_kernels, ctrl.prepare, ctrl.reset, ctrl.step, bool(rig))
    mod = _by_kernels.get(key)
    if mod is None:
        importlib.import_module(plant_kernels)
        mod = _by_kernels[key] = load_rendered(*_render(plant_kernels, ctrl, rig))
    return mod


_RT_TEMPLATE = Path(__file__).with_name("_rt_template.py")


def realtime_module(plant_kernels: str, ctrl):
    """The real-time step (``rt_step``, ``rt_reset``) of a compiled controller on a plant,
    rendered from ``_rt_template.py`` once per process (see :class:`dipc.realtime.Realtime`)."""
    key = ("rt", plant_kernels, ctrl.prepare, ctrl.reset, ctrl.step)
    mod = _by_kernels.get(key)
    if mod is None:
        importlib.import_module(plant_kernels)
        tag, lines, sources = _bindings(plant_kernels, ctrl, "")
        mod = _by_kernels[key] = load_rendered(
            *render(_RT_TEMPLATE, lines, {}, "dipc_rt_" + tag, sources))
    return mod


def _spec_arrays(plant):
    """(target, tol, angle flags, actuated entries) of a plant as arrays, made once per plant."""
    got = _specs.get(id(plant))
    if got is None or got[0] is not plant:
        st = plant.state
        got = _specs[id(plant)] = (plant, (
            np.array(st.target, dtype=float), np.array(st.tol, dtype=float),
            np.array(st.angles, dtype=np.bool_), np.array(plant.actuated, dtype=np.int64)))
    return got[1]


_specs: dict[int, tuple] = {}


def no_rig(plant):
    """The rig configuration of a run without one (:meth:`dipc.rig.Rig.config` of ``Rig()``)."""
    return np.zeros(blocks(plant.n_state // 2, plant.n_input)["size"])


#: One run's plant and clock (the template's plant and sim blocks): ``params`` the simulated
#: plant's parameter array, ``start`` its state, ``u_max`` one limit per input, ``box`` = (lo,
#: hi, why) from :meth:`Plant.box`, ``noise`` an (n_steps + 1, n) array of the measurement
#: noise or zero rows, ``delay`` samples of measurement delay, every ``record_every``-th sample
#: recorded.
Sim = namedtuple("Sim", "params start n_steps dt substeps u_max box noise delay record_every",
                 defaults=(0, 1))
#: Many runs' plants and clocks, a row per run: ``box`` = (lo rows, hi rows, why: shared),
#: ``noise_std`` the measurement noise σ (runs × n) and ``seeds`` each run's noise seed; the
#: other fields as :data:`Sim`'s.
Batch = namedtuple("Batch", "params start n_steps dt substeps u_max box noise_std seeds delay")
#: The template's rig block: ``config`` the rig configuration (:meth:`dipc.rig.Rig.config`;
#: None: none), ``model`` its estimator's model parameters (None: the simulated plant's),
#: ``input_noise`` the actuators' noise, ``pushes`` the state increments pushed in,
#: ``disturbance`` the external torques per step and input (through the plant's actuation
#: already: :func:`dipc.sim.checks.disturbance_rows`; they run on the rig's path, which a run
#: with them takes even without a rig). For :func:`run`: input noise draws (n_steps + 1, m),
#: pushes (P, 1 + n) (sample index, state increments; sorted), torques (steps, m); for
#: :func:`run_batch` a row per run: configurations, models, the input noise σ (runs × m),
#: pushes (runs, P, 1 + n) (sample index < 0: none), torques (runs, steps, m; zero steps: none).
RigArrays = namedtuple("RigArrays", "config model input_noise pushes disturbance",
                       defaults=(None,) * 5)


def _rig_block(plant, rig, params, runs: int | None = None) -> RigArrays:
    """:data:`RigArrays` ``rig`` as the loop's arrays (no field None), of one run or (``runs``)
    a row per run; a field None in ``rig``: none. A run with external torques takes the rig's
    path (``RC_ON``; an otherwise empty rig changes nothing there)."""
    rig = rig or RigArrays()
    lead, given = (() if runs is None else (runs,)), partial(np.ascontiguousarray, dtype=float)
    rc = np.tile(no_rig(plant), lead + (1,)) if rig.config is None else given(rig.config)
    m = plant.n_input
    dist = np.zeros(lead + (0, m)) if rig.disturbance is None else given(rig.disturbance)
    if dist.shape[-2] > 0:
        rc = rc.copy()
        rc[..., RC_ON] = 1.0
    return RigArrays(
        rc, params if rig.model is None else given(rig.model),
        np.zeros((runs or 0, m)) if rig.input_noise is None else given(rig.input_noise),
        np.zeros(lead + (0, plant.n_state + 1)) if rig.pushes is None else given(rig.pushes),
        dist)


def run(plant, ctrl, sim, rig=None, record: bool = True) -> dict:
    """One closed-loop run of ``ctrl`` (a CompiledController) on ``plant``: ``sim`` the run
    (:data:`Sim`), ``rig`` its rig (:data:`RigArrays`; None: none). Returns the record
    (``t``, ``states``, ``inputs``, ``modes``; empty unless ``record``), the peaks, the final
    state and the metrics (see the template's ``run``)."""
    rig_block = _rig_block(plant, rig, sim.params)
    mod = loop_module(plant.kernels, ctrl, rig_block.config[RC_ON] > 0.0)
    n, m = plant.n_state, plant.n_input
    rows = sim.n_steps // sim.record_every + 2 if record else 0
    out_t, out_s = np.empty(rows), np.empty((rows, n))
    out_u, out_m = np.empty((rows, m)), np.empty(rows, dtype=np.int64)
    slots = ctrl.metric_slots()
    # the per-run outputs as views of one block (fewer allocations per call)
    block = np.empty(m + 3 * n + mod.N_SCALARS + slots.shape[0])
    peak_u, peak_s, peak_before, final, scal, cmet = np.split(
        block, np.cumsum((m, n, n, n, mod.N_SCALARS)))
    nrec = mod.run(
        (sim.params, np.asarray(sim.start, dtype=float), np.asarray(sim.u_max, dtype=float),
         *sim.box, *_spec_arrays(plant)),
        (ctrl.config, ctrl.memory, ctrl.mode_slot, ctrl.catch_mode, ctrl.stop_slot, slots),
        (sim.noise, int(sim.delay), *rig_block),
        (int(sim.n_steps), float(sim.dt), int(sim.substeps), int(sim.record_every)),
        (out_t, out_s, out_u, out_m, peak_u, peak_s, peak_before, final, scal, cmet))
    return {"t": out_t[:nrec].copy(), "states": out_s[:nrec].copy(), "inputs": out_u[:nrec].copy(),
            "modes": out_m[:nrec].copy(), "peak_u": peak_u.copy(), "peak_s": peak_s.copy(),
            "peak_before": peak_before.copy(), "final": final.copy(),
            "success": bool(scal[mod.SC_SUCCESS] > 0.5),
            "reason": int(scal[mod.SC_REASON]), "t_end": float(scal[mod.SC_T_END]),
            "t_catch": float(scal[mod.SC_T_CATCH]), "work": float(scal[mod.SC_WORK]),
            "controller": dict(zip(ctrl.metrics, cmet.tolist(), strict=True))}


def run_batch(plant, ctrl, configs, runs, rig=None, record_every: int | None = None) -> dict:
    """Many runs of one (plant, controller kernels) pair in parallel: chunks of rows of the
    compiled ``run_rows`` on numba's thread count of threads (:func:`dipc._util.threads.spread`).

    ``ctrl`` a CompiledController whose kernels, memory size and slots all runs share,
    ``configs`` the packed controller configurations (a row per run), ``runs`` the runs
    (:data:`Batch`), ``rig`` their rigs (:data:`RigArrays`, a row per run; None: none).
    ``record_every=k`` also records every k-th sample of each run (NaN-padded)."""
    s0 = runs.start
    n_runs, n, m = s0.shape[0], plant.n_state, plant.n_input
    rig_block = _rig_block(plant, rig, runs.params, n_runs)
    rc = rig_block.config
    mod = loop_module(plant.kernels, ctrl, bool(n_runs) and bool(np.any(rc[:, RC_ON] > 0.0)))
    rows = 0 if record_every is None else int(np.max(runs.n_steps)) // record_every + 2
    out_t, out_s = np.full((n_runs, rows), np.nan), np.full((n_runs, rows, n), np.nan)
    out_u = np.full((n_runs, rows, m), np.nan)
    out_m = np.full((n_runs, rows), -1, dtype=np.int64)
    slots = ctrl.metric_slots()
    peak_u, peak_s, peak_before, final, scal, cmet = (
        np.empty((n_runs, w)) for w in (m, n, n, n, mod.N_SCALARS, slots.shape[0]))
    spread(
        mod.run_rows, n_runs,
        (runs.params, s0, runs.u_max, *runs.box, *_spec_arrays(plant)),
        (configs, ctrl.memory_size, ctrl.mode_slot, ctrl.catch_mode, ctrl.stop_slot, slots),
        (runs.noise_std, runs.seeds, runs.delay, *rig_block),
        (runs.n_steps, runs.dt, runs.substeps, record_every or 1),
        (out_t, out_s, out_u, out_m, peak_u, peak_s, peak_before, final, scal, cmet))
    out = {"peak_u": peak_u, "peak_s": peak_s, "peak_before": peak_before, "final": final,
           "success": scal[:, mod.SC_SUCCESS] > 0.5, "reason": scal[:, mod.SC_REASON].astype(np.int64),
           "t_end": scal[:, mod.SC_T_END].copy(), "t_catch": scal[:, mod.SC_T_CATCH].copy(),
           "work": scal[:, mod.SC_WORK].copy(),
           "controller": {k: cmet[:, i].copy() for i, k in enumerate(ctrl.metrics)}}
    if record_every is not None:
        out.update(t=out_t, states=out_s, inputs=out_u, modes=out_m)
    return out
