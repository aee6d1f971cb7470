"""Many closed-loop runs of the paper's pair at once: :func:`simulate_many`, the 0.1 face of
:func:`dipc.runs.simulate_many_plant`.

The runs are spread over the cores in chunks on threads (:func:`dipc.loop.run_batch`), each on
the very loop :func:`dipc.simulate` compiles, so a batch run and a single run from the same
start give the same metrics. Only per-run metrics are kept unless trajectories are asked for
(about 2 kB per run, counted against ``dipc.sim.LIMITS['bytes']``).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Sequence

import numpy as np

from .._physics import D2, L1, M2, G
from ..control import SwingUpConfig
from ..errors import ConfigError, field_error
from ..params import PAPER, PARAM_FIELDS, Params
from . import SimConfig, runs, warn_if_degrees
from .runs import _positive_tuple, _rows, limits_pair

_CFG_FIELDS = {f.name for f in dataclasses.fields(SwingUpConfig)}
_SIM_FIELDS = {f.name for f in dataclasses.fields(SimConfig)} - {"record_every"}
_PLANT_FIELDS = {"plant_" + f for f in PARAM_FIELDS}

#: the metric keys returned by simulate_many (NaN for a time that never came)
METRIC_KEYS = ("success", "t_pump_end", "t_balance", "maneuvers", "drains", "max_abs_u1",
               "max_abs_u2", "max_abs_x", "max_abs_x_before_balance", "final_state", "E2T",
               "stop_reason", "t_end", "n_lost", "energy_spent")


def simulate_many(initial_states, duration: float = 8.0, *, params: Params | Sequence[Params] = PAPER,
                  plant: Params | Sequence[Params] | str | None = None, seed: int | None = None,
                  trajectories: int | None = None, threads: int | None = None,
                  controller: str | None = None, profile: str | None = None, pushes=None,
                  **overrides) -> dict[str, np.ndarray]:
    """Run the full swing-up from each row of ``initial_states`` (n, 6); per-run metrics out.

    ``profile`` (a box name such as ``"realistic"``, or a box file) applies a box's limits,
    rig and controller settings first; ``overrides`` change them again. ``pushes``: a list of
    (time [s], 6 state increments) for every run, or one such list per run. ``plant=
    "pendubot"`` (a registry name) and/or ``controller="lqr"`` run any compiled controller of
    the registry on any plant instead (:func:`dipc.runs.simulate_many_plant`).

    ``params`` is the model the controllers are designed with (one, or one per run); ``plant``
    the simulated plant (default: the same), for model-mismatch studies. ``overrides`` are
    fields of :class:`~dipc.control.SwingUpConfig` (``k1``, ``k3``, ``alpha``, …), of
    :class:`~dipc.sim.SimConfig` (``control_rate``, ``u1_max``, ``u2_max`` (the simulator's
    limits and the controller's), ``rail``, ``th1_limits``, ``noise_std``, ``delay``, …) or
    ``plant_<field>`` (e.g. ``plant_m2``), each a scalar or one value per run; the defaults are
    those of ``dipc simulate``. ``trajectories=k`` also returns every k-th sample of each run
    (``t``, ``states``, ``inputs``, ``modes``; NaN-padded after an early stop); ``threads`` caps
    numba's thread count for this call.

    The paper's pair's face of :func:`dipc.runs.simulate_many_plant`: the same checks, loop and
    random numbers for the same seed (in the order :func:`dipc.runs.run_prepared` documents).
    Returns a dict of arrays with the keys of :data:`METRIC_KEYS` (``success`` bool,
    ``maneuvers`` int, ``final_state`` (n, 6), ``stop_reason`` str; NaN for a time that never
    came; ``energy_spent`` [J] as :func:`dipc.metrics.energy_spent`, accumulated inside the
    loop); empty arrays for no starts.
    """
    try:
        shape = np.shape(initial_states)
    except ValueError:           # rows of different lengths: prepare_many names them
        shape = ()
    n = shape[0] if len(shape) == 2 else 1
    _check_plant(plant, n)
    if profile is not None and profile != "":
        on = plant if isinstance(plant, str) else "dipc"
        if controller is None and on != "dipc" and isinstance(profile, str):
            controller = _profile_box(profile, on).controller   # the box's own controller
        overrides = _with_profile(profile, len(np.atleast_2d(np.asarray(initial_states, dtype=object))),
                                  overrides, on, controller)
    if isinstance(plant, str) or controller is not None:
        if not (plant in (None, "dipc") and isinstance(controller, (str, type(None)))
                and controller in (None, "albahkali")):
            # ``params``: the model the controller is designed with (PAPER, the default, is the
            # DIPC's: another plant's default model is its own)
            return runs.simulate_many_plant(initial_states, duration, plant=plant or "dipc",
                                            controller=controller or "albahkali", seed=seed,
                                            params=None if params is PAPER else params,
                                            pushes=pushes, trajectories=trajectories,
                                            threads=threads, **overrides)
        plant = None  # the paper's pair: this face, with every override
    batch = runs.prepare_batch(initial_states, duration, pushes, plant="dipc",
                               controller="albahkali", params=params, plant_params=plant,
                               **_generic_settings(overrides, n))
    warn_if_degrees(batch["x0"], "initial_states")
    r = runs.run_prepared(batch, seed=seed, trajectories=trajectories, threads=threads)
    return _paper_metrics(r, batch["model_rows"], trajectories is not None)


def _paper_metrics(r: dict, m: np.ndarray, trajectories: bool) -> dict[str, np.ndarray]:
    """:func:`simulate_many`'s result (:data:`METRIC_KEYS`, and the samples with
    ``trajectories``) from :func:`dipc.runs.run_prepared`'s ``r`` and the design models' rows
    ``m``."""
    out = {"success": r["success"], "t_pump_end": r["t_pump_end"], "t_balance": r["t_catch"],
           "maneuvers": r["maneuvers"].astype(np.int64), "drains": r["drains"].astype(np.int64),
           "max_abs_u1": r["max_abs_u"][:, 0].copy(), "max_abs_u2": r["max_abs_u"][:, 1].copy(),
           "max_abs_x": r["max_abs_state"][:, 0].copy(),
           "max_abs_x_before_balance": r["max_abs_state_before_catch"][:, 0].copy(),
           "final_state": r["final_state"],
           # the controller's target E2T (from the model it was designed with), as
           # metrics.summary(traj, params) reports it; the plant may differ (model mismatch)
           "E2T": m[:, M2] * m[:, G] * (m[:, L1] + m[:, D2]),
           "stop_reason": r["stop_reason"], "t_end": r["t_end"],
           "n_lost": r["n_lost"].astype(np.int64), "energy_spent": r["energy_spent"]}
    if trajectories:
        out.update(t=r["t"], states=r["states"], inputs=r["inputs"], modes=r["modes"])
    return out


def _check_plant(plant, n: int) -> None:
    """``plant``: None, one registry name, or the simulated DIPC's parameters (one or a list)."""
    if plant is None or isinstance(plant, (str, Params)):
        return
    vals = list(plant) if isinstance(plant, (list, tuple)) else [plant]
    if any(isinstance(v, str) for v in vals):
        raise field_error(ConfigError, "plant", vals, "one registry name for the whole batch (a "
                          "batch runs one plant: one call per plant), or dipc.Params (one per run)")
    bad = [v for v in vals if not isinstance(v, Params)][:1]
    if bad:
        raise field_error(ConfigError, "plant", type(bad[0]).__name__,
                          "a dipc.Params (or one per run), or a registry name")
    if isinstance(plant, (list, tuple)) and len(vals) != n:
        raise field_error(ConfigError, "plant", f"{len(vals)} parameter sets", f"one or {n} (one per run)")


def _generic_settings(overrides: dict, n: int) -> dict:
    """The face's overrides as settings of :func:`dipc.runs.prepare_many`: ``u1_max`` /
    ``u2_max`` limit the simulator (``u_max``) and the controller (its settings of those
    names), ``th1_limits`` are ``joint_limits["joint1"]``; every other name is the same."""
    unknown = sorted(set(overrides) - _CFG_FIELDS - _SIM_FIELDS - _PLANT_FIELDS)
    if unknown:
        near = difflib.get_close_matches(unknown[0], sorted(_CFG_FIELDS | _SIM_FIELDS | _PLANT_FIELDS), 1)
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        raise field_error(ConfigError, unknown[0], overrides[unknown[0]],
                          "a SwingUpConfig or SimConfig field or plant_<parameter>" + hint)
    kw = {k: v for k, v in overrides.items() if k != "th1_limits"}
    if "u1_max" in overrides or "u2_max" in overrides:
        u1, u2 = (_limit_column(k, overrides.get(k, math.inf), n) for k in ("u1_max", "u2_max"))
        kw["u_max"] = (u1[0], u2[0]) if len(u1) == len(u2) == 1 else [
            (a, b) for a, b in zip(u1 * (n // len(u1)), u2 * (n // len(u2)), strict=True)]
    if "th1_limits" in overrides:
        col = _rows("th1_limits", overrides["th1_limits"], n, 2)
        rows = [col[0]] if not isinstance(col, list) else col
        for lim in dict.fromkeys(rows):
            limits_pair("th1_limits", list(lim))
        kw["joint_limits"] = [{"joint1": lim} for lim in rows] if isinstance(col, list) else {
            "joint1": rows[0]}
    return kw


def _limit_column(name: str, value, n: int) -> list:
    """An actuator limit of the face, one number > 0 (inf for none) for all runs or one per run:
    the list of them (one entry, or n)."""
    col = _rows(name, value, n, None)
    return [_positive_tuple(name, v, one=True)[0] for v in (col if isinstance(col, list) else [col[0]])]


def _profile_box(name: str, plant: str):
    """The box a profile names, refused unless it is a box of ``plant``."""
    from ..boxes import load as load_box
    from ..boxes import names as box_names

    box = load_box(name, "profile")
    if (box.plant or "dipc") != plant:
        ours = ", ".join(box_names(plant)) or "none shipped"
        raise field_error(ConfigError, "profile", name,
                          f"a profile of the {plant} ({ours}): it is a profile of the "
                          f"{box.plant or 'dipc'}")
    return box


def _with_profile(profile, n: int, overrides: dict, plant: str = "dipc",
                  controller: str | None = None) -> dict:
    """``overrides`` on top of a profile (a box name or file, a box of ``plant``), or of one
    profile per run (a list; '' for none): the boxes' limits, rigs and controller settings as
    per-run values, a key no box of a run sets at its default; an override given explicitly
    wins."""
    if isinstance(profile, str):
        return {**_profile_box(profile, plant).batch_overrides(controller), **overrides}
    names = list(profile)
    if len(names) != n or not all(isinstance(p, str) for p in names):
        raise field_error(ConfigError, "profile", f"{len(names)} values",
                          f"a box name, or {n} (one per run; '' for none)")
    boxes = {p: _profile_box(p, plant).batch_overrides(controller) for p in dict.fromkeys(names) if p}
    keys = {k for b in boxes.values() for k in b} - set(overrides)
    cfg, sim = SwingUpConfig(), SimConfig()
    base = {k: getattr(cfg, k) if k in _CFG_FIELDS else getattr(sim, k) for k in keys}
    out = {k: [boxes[p].get(k, base[k]) if p else base[k] for p in names] for k in keys}
    return {**out, **overrides}


#: any compiled controller of the registry on any plant: :func:`dipc.runs.simulate_many_plant`
#: (the name this function had first)
simulate_many_generic = runs.simulate_many_plant
