"""One chunk of a study on the compiled batch path: plan rows in, metric columns out.

:func:`run_chunk` is what every executor runs (in a local worker process, a Dask worker or the
calling process). It turns the plan's axis columns into the arguments of
:func:`dipc.simulate_many` — start states, the controller's model, ``plant_<p>`` overrides,
SwingUpConfig and SimConfig fields, LQR weights and noise — runs the batch and returns the metric
columns the study keeps. It is a pure function of its task, so any worker gives the same rows.
"""

from __future__ import annotations

import functools
import threading
import warnings

import numpy as np

from ..batch import simulate_many
from ..control import SwingUpConfig, SwingUpController
from ..core.registry import plant as registered
from ..errors import ConfigError, DipcError, DipcWarning
from ..sim import SimConfig, check_run_size
from ..sim.runs import RunError, prepare_many, simulate_many_plant
from .axes import AXES, DIPC_TABLE, STATE, VECTORS, table_for

#: numba's parallel kernels are not meant to be entered by several Python threads at once
#: (a Dask worker with threads, an in-process cluster): serialize the calls of one process.
_LOCK = threading.Lock()

_PARTS = {c for comps in VECTORS.values() for c in comps}
_CONTROL = [n for n, a in AXES.items() if a.group == "control" and n not in _PARTS]
#: the controller's vector settings besides the LQR weights (the friction it knows)
_CONTROL_VECTORS = [v for v, comps in VECTORS.items() if AXES[comps[0]].group == "control"]
_SIM = [n for n, a in AXES.items() if a.group == "sim"]
_LQR_Q = [f"lqr_q_{s}" for s in STATE]
_LQR_R = ["lqr_r_u1", "lqr_r_u2"]


def _py(v):
    """numpy scalars (bool, int, float, str) as Python ones (the config dataclasses check
    isinstance int/bool)."""
    return v.item() if isinstance(v, (np.bool_, np.integer, np.floating, np.str_)) else v


class Columns:
    """Per-run values of every axis: a plan column where there is one, else the base value."""

    def __init__(self, columns: dict, base: dict, table=None):
        self.cols = columns
        self.base = base
        self.n = len(columns["run"])
        self.axes = AXES if table is None else table.axes

    def get(self, name: str) -> np.ndarray:
        if name in self.cols:
            return np.asarray(self.cols[name])
        v = self.base[name]
        if v is None and name.startswith("plant_"):
            return self.get("model_" + name[6:])
        return np.full(self.n, v)

    def varies(self, name: str) -> bool:
        return name in self.cols

    def differs(self, name: str) -> bool:
        """Set to something other than the registry default (in a column or in [fixed])."""
        return self.varies(name) or self.base[name] != self.axes[name].default

    def put(self, out: dict, name: str) -> None:
        """``out[name]`` where the runs set ``name``: its column (Python values; ``plant_<p>``:
        floats) where it varies, else its [fixed] value where that differs from the default."""
        cast = float if name.startswith("plant_") else _py
        if self.varies(name):
            out[name] = [cast(v) for v in self.get(name)]
        elif self.differs(name):
            out[name] = cast(self.base[name])


def model_rows(c: Columns, fields, ref):
    """The controller's model of every run: one parameter set (``ref`` with [fixed]'s values)
    when no ``model_<field>`` varies, else one per run (``ref`` with the run's values), each
    distinct set made once."""
    mnames = [f"model_{p}" for p in fields]
    if not any(c.varies(m) for m in mnames):
        return ref.replace(**{p: float(c.base[f"model_{p}"]) for p in fields})
    keys = [tuple(map(float, row)) for row in np.column_stack([c.get(m).astype(float)
                                                               for m in mnames])]
    made = {key: ref.replace(**dict(zip(fields, key, strict=True))) for key in dict.fromkeys(keys)}
    return [made[key] for key in keys]


def noise_std(c: Columns, noise_profile, state=STATE) -> np.ndarray:
    """(n, len(state)) σ of the measurement noise of each run: noise_<s> + noise_level ·
    noise_profile."""
    std = np.column_stack([c.get(f"noise_{s}").astype(float) for s in state])
    return std + c.get("noise_level").astype(float)[:, None] * np.asarray(noise_profile, dtype=float)


def _arguments(c: Columns, model: str, noise_profile, table) -> tuple:
    """(initial_states, params, settings) of plan rows of ``table``'s pair: the starts, the
    controller's model of every run (:func:`model_rows`), and each ``plant_<p>``, controller
    setting (a vector as rows; the paper's pair: one tuple when every run has the same) and
    noise σ the runs set."""
    pl = registered(table.plant)
    x0 = np.column_stack([c.get(f"start_{s}").astype(float) for s in table.state])
    params = model_rows(c, pl.param_fields, pl.preset(model))
    kw: dict = {}
    parts = {comp for comps in table.vectors.values() for comp in comps}
    for name, ax in table.axes.items():
        if ax.group in ("plant", "control") and name not in parts:
            c.put(kw, name)
    for vec, comps in table.vectors.items():
        if table.axes[comps[0]].group == "control" and any(c.differs(k) for k in comps):
            rows = np.column_stack([c.get(k).astype(float) for k in comps])
            one = table.paper_pair and len(np.unique(rows, axis=0)) == 1
            kw[vec] = tuple(rows[0].tolist()) if one else rows
    std = noise_std(c, noise_profile, table.state)
    if np.any(std > 0):
        kw["noise_std"] = std
    return x0, params, kw


def batch_arguments(columns: dict, base: dict, model: str, noise_profile) -> tuple:
    """(initial_states, params, overrides) for simulate_many from plan rows of the paper's
    pair: :func:`_arguments`, its LQR weights times their factors and every simulator axis."""
    c = Columns(columns, base)
    x0, params, ov = _arguments(c, model, noise_profile, DIPC_TABLE)
    if any(c.differs(k) for k in _LQR_Q + _LQR_R + ["lqr_q_scale", "lqr_r_scale"]):
        q = np.column_stack([c.get(k).astype(float) for k in _LQR_Q]) * c.get("lqr_q_scale")[:, None]
        r = np.column_stack([c.get(k).astype(float) for k in _LQR_R]) * c.get("lqr_r_scale")[:, None]
        ov["lqr_q"] = q if len(np.unique(q, axis=0)) > 1 else tuple(q[0])
        ov["lqr_r"] = r if len(np.unique(r, axis=0)) > 1 else tuple(r[0])
    for name in _SIM:
        c.put(ov, name)
    return x0, params, ov


def validate_rows(columns: dict, base: dict, model: str, noise_profile,
                  paths: dict | None = None, duration: float | None = None,
                  table=None) -> None:
    """Build every distinct configuration the rows of the pair of ``table`` (None: the paper's)
    ask for, so that a bad value of any axis is reported, with its sweep and run, before the
    study starts and not in the middle of it (the core's own rules; each distinct
    configuration is built once). Another pair: every run's settings and controller as
    :func:`dipc.runs.prepare_many` builds them. The paper's: SwingUpConfig, SimConfig (with the
    run's noise; its run size for ``duration``, as the batch checks it), Params of plant and
    model, and the controller with its LQR design."""
    table = DIPC_TABLE if table is None else table
    c = Columns(columns, base, table)
    _check_noise(c, columns, paths, table)
    try:   # a model parameter: Params names the field
        if table.paper_pair:
            x0, params, ov = batch_arguments(columns, base, model, noise_profile)
        else:
            x0, kw = plant_batch_arguments(columns, base, model, noise_profile, table)
    except DipcError as exc:
        raise ConfigError(str(exc)) from None
    bad = np.argwhere(~np.isfinite(x0))   # every run's start finite
    if bad.size:
        i, j = bad[0]
        raise _row_error(columns, int(i), ConfigError(
            f"start_{table.state[j]} = {float(x0[i, j])!r}: must be finite"), paths)
    if not table.paper_pair:
        try:
            prepare_many(x0, duration, **kw)
        except RunError as exc:
            raise _row_error(columns, exc.run, exc, paths) from None
        except DipcError as exc:
            raise ConfigError(str(exc)) from None
        return
    std = noise_std(c, noise_profile)

    def per_run(name, i):   # run i's value: one for all runs, or a list or rows of one per run
        v = ov[name]
        return v[i] if isinstance(v, list) or getattr(v, "ndim", 0) == 2 else v

    vecs = ("lqr_q", "lqr_r", *_CONTROL_VECTORS)
    cfg_keys = [k for k in ov if k in _CONTROL or k in vecs]
    sim_keys = [k for k in ov if k in _SIM and k != "profile"]   # (a profile: checked by its axis)
    plant_keys = [k for k in ov if k.startswith("plant_")]
    # each distinct simulator setting, controller (with its LQR design) and plant built once
    @functools.cache
    def sim_of(items) -> SimConfig:
        cfg = SimConfig(**dict(items))
        if duration is not None:
            check_run_size(duration, cfg, recorded=False)
        return cfg

    plant_of = functools.cache(lambda pm, items: pm.replace(**dict(items)))

    @functools.cache
    def controller_of(pm, items, rate) -> None:
        SwingUpController(pm, SwingUpConfig(**dict(items)), control_rate=rate)   # (checks the rate)

    for i in range(len(x0)):
        ck = {k: tuple(map(float, per_run(k, i))) if k in vecs else per_run(k, i)
              for k in cfg_keys}
        sk = {k: per_run(k, i) for k in sim_keys}
        sk["noise_std"] = tuple(float(x) for x in std[i])
        pm = params[i] if isinstance(params, list) else params
        try:
            rate = sim_of(tuple(sorted(sk.items()))).control_rate
            controller_of(pm, tuple(sorted(ck.items())), rate)
            plant_of(pm, tuple(sorted((k[6:], float(per_run(k, i))) for k in plant_keys)))
        except DipcError as exc:
            raise _row_error(columns, i, exc, paths) from None
        except (TypeError, ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            # a value the core did not name (e.g. an LQR design that has no solution)
            raise _row_error(columns, i, ConfigError(
                f"{type(exc).__name__}: {exc} (the controller cannot be built for this run)"),
                paths) from None


def _check_noise(c: Columns, columns, paths, table) -> None:
    """Each run's noise σ's and ``noise_level`` finite and ≥ 0 (the study's own rule), else the
    first bad run's one line."""
    for name in [*table.vectors["noise_std"], "noise_level"]:
        v = c.get(name).astype(float)
        bad = np.flatnonzero(~(np.isfinite(v) & (v >= 0)))
        if bad.size:
            i = int(bad[0])
            allowed = ("a finite number ≥ 0" if not table.paper_pair
                       else "a finite multiple ≥ 0 of noise_profile" if name == "noise_level"
                       else f"a finite σ ≥ 0 [{table.axes[name].unit}]")   # (the paper's words)
            raise _row_error(columns, i, ConfigError(f"{name} = {float(v[i])!r}: must be "
                                                     f"{allowed}"), paths)


def validate_plan(spec, plan) -> None:
    """validate_rows for a whole study plan, with the sweeps' key paths in the messages."""
    validate_rows(plan.columns, plan.base, spec.model, spec.noise_profile, plan.paths,
                  spec.duration, spec.axes)


# --------------------------------------------------------------------------- any other pair

def plant_batch_arguments(columns: dict, base: dict, model: str, noise_profile, table) -> tuple:
    """(initial_states, keyword arguments of :func:`dipc.runs.simulate_many_plant`) from plan
    rows of a study of another (plant, controller) pair than the paper's: every axis of the
    pair's table (:func:`dipc.studies.axes.table_for`) in the form that function takes."""
    c = Columns(columns, base, table)
    x0, params, kw = _arguments(c, model, noise_profile, table)
    for name in ("control_rate", "substeps", "rail", "delay"):
        if name in table.axes:
            c.put(kw, name)
    limits = [f"{u}_max" for u in table.inputs]
    if any(c.differs(k) for k in limits):
        kw["u_max"] = np.column_stack([c.get(k).astype(float) for k in limits])
    return x0, {"plant": table.plant, "controller": table.controller, "params": params, **kw}


def _metric_columns(run, metrics, res: dict, state, inputs=None) -> dict:
    """The columns a chunk returns: ``run``, each kept metric of the batch result ``res``
    (final_state as final_<state entry>) and the outcome. ``inputs`` given (another pair than
    the paper's): max_abs_<input> and max_abs_<state entry> are columns of res's max_abs_u and
    max_abs_state, and the catch time is t_catch (the paper's pair: t_balance)."""
    out = {"run": np.asarray(run, dtype=np.int64)}
    for m in metrics:
        peak = m[8:] if m.startswith("max_abs_") and inputs is not None else None
        if m == "final_state":
            for j, s in enumerate(state):
                out[f"final_{s}"] = res["final_state"][:, j].astype(float)
        elif m == "stop_reason":
            out[m] = np.asarray(res[m]).astype(str)
        elif peak is not None and peak in inputs + state:
            key, names = ("max_abs_u", inputs) if peak in inputs else ("max_abs_state", state)
            out[m] = res[key][:, names.index(peak)].astype(float)
        else:
            out[m] = np.asarray(res[m])
    t_catch = res["t_catch"] if inputs is not None else res["t_balance"]
    out["outcome"] = outcomes(res["success"], t_catch, res["stop_reason"])
    return out


def _row_error(columns, i, exc, paths=None) -> ConfigError:
    """The core's message, prefixed with the sweep (its key path and name) and the run."""
    sweep = str(columns["sweep"][i]) if "sweep" in columns else "?"
    path = (paths or {}).get(sweep)
    where = f"{path} ({sweep!r})" if path else f"sweep {sweep!r}"
    return ConfigError(f"{where}, run {int(columns['run'][i])}: {exc}")


#: what became of a run (the ``outcome`` column): balanced at the end within the success
#: tolerances; caught by the LQR but not yet settled when the duration ran out; anything else
OUTCOMES = ("success", "caught, not settled", "failed")


def outcomes(success, t_balance, stop_reason) -> np.ndarray:
    """The outcome of each run (:data:`OUTCOMES`): a run that is not a success but was caught
    (t_balance is a time) and ran to the end of the duration (stop reason "duration") is
    "caught, not settled" — a longer duration may make it a success; else "failed"."""
    success = np.asarray(success, dtype=bool)
    caught = (np.isfinite(np.asarray(t_balance, dtype=float))
              & (np.asarray(stop_reason).astype(str) == "duration"))
    return np.where(success, OUTCOMES[0], np.where(caught, OUTCOMES[1], OUTCOMES[2]))


def run_chunk(task: dict) -> dict:
    """Run one chunk: ``task`` holds ``columns`` (plan rows), ``base``, ``model``,
    ``noise_profile``, ``duration``, ``metrics``, ``seed``, ``threads`` and, for another pair
    than the paper's (run by simulate_many_plant, not simulate_many), ``plant`` and
    ``controller``; returns the metric columns (and ``run``) as NumPy arrays.

    Silent about DipcWarnings: :func:`validate_plan` built every configuration of the plan in
    the calling process before the study started, and warned there, once and in one line; a
    worker process repeating it would print it again, in Python's two-line format."""
    cols, args = task["columns"], (task["base"], task["model"], task["noise_profile"])
    table = table_for(task.get("plant", "dipc"), task.get("controller", "albahkali"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DipcWarning)
        if table.paper_pair:
            x0, params, ov = batch_arguments(cols, *args)
            run, kw, inputs = simulate_many, {"params": params, **ov}, None
        else:
            x0, kw = plant_batch_arguments(cols, *args, table)
            run, inputs = simulate_many_plant, table.inputs
        with _LOCK:
            res = run(x0, task["duration"], seed=task["seed"], threads=task.get("threads"), **kw)
        return _metric_columns(cols["run"], task["metrics"], res, table.state, inputs)


def warm_up(spec=None) -> None:
    """Compile (or load from numba's cache) the batch kernel of the study's pair (None: the
    paper's) in this process, so that worker processes started afterwards load one cache
    instead of each compiling it (:func:`dipc.simulate_many` runs that same kernel)."""
    t = DIPC_TABLE if spec is None else spec.axes
    with _LOCK:
        simulate_many_plant(np.array([[t.axes[f"start_{s}"].default for s in t.state]]), 0.002,
                            plant=t.plant, controller=t.controller, threads=1, seed=0,
                            noise_std=np.full(len(t.state), 1e-9))


__all__ = ["run_chunk", "batch_arguments", "validate_rows", "validate_plan"]
