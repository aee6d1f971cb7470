"""The benchmark: every swing-up controller of the DIPC × box × start, scored on one leaderboard.

``dipc benchmark --out DIR`` (:func:`run_benchmark`) runs each controller from each start of
each box's start set on the compiled batch path, reads the criteria of every run off its record
(:mod:`dipc.criteria`), and writes ``DIR/leaderboard.csv`` and ``DIR/leaderboard.md`` (one row
per controller and box, :data:`COLUMNS` then :data:`EXTRA_COLUMNS`) and figures in
``DIR/figures/``: a bar chart per criterion and, per box, the paper's start run by every
controller overlaid (x, θ1, θ2, u1, u2).

Controllers are registry names (:func:`dipc.controllers`). By default the benchmark runs every
controller registered for the DIPC first (``register_controller(..., plants=("dipc", …))``): the
swing-up controllers of this plant. Today those are ``albahkali``, ``energy`` and ``trajopt``;
a new one joins by being registered, and nothing else. Each runs on
:func:`dipc.runs.simulate_many_plant` (the paper's too: the same runs as on
:func:`dipc.simulate_many`, its face). A controller that declares the settings ``u1_max`` /
``u2_max`` (or ``u_max``) is given the box's input limits, as the paper's plans with them; one
that declares ``rail_max`` and ``th1_min``/``th1_max`` the box's rail and link-1 range, and one
that declares ``plan_start`` each run's start (a planner: ``trajopt``). A controller reporting a
``solve_time`` metric fills the ``solve_time_median`` column.

Start sets: :data:`NAMED_STARTS` (the paper's start (34) and both links hanging) and seeded
random starts at rest (cart at 0, θ1 and θ2 uniform in the box's ranges); a box's
``[benchmark]`` table narrows them (the ``restricted`` box: the paper's start and link 1 near
upright). ``--starts FILE`` replaces the named starts of every box. A start outside a box's
limits is not run in that box (counted in the ``skipped`` column).

The folder is resumable: each (controller, box) cell's per-run criteria go to
``DIR/runs/CONTROLLER--BOX.json`` (and its paper's-start record to ``….npz``) under a key of
everything that made them; a later call with the same settings reuses them, one with other
settings is refused unless ``force``. (Not the study machinery: a study keeps metrics the
loop reports, and the criteria here need every run's record, which its chunks do not return.)

The robustness score (:func:`run_robustness`, not with ``--quick``: its column is then NaN, ``—``
in the Markdown) varies one plant parameter at a time by ±25 % in 21 steps, the controller
keeping the nominal model, from the box's named starts, on the same batch paths. (Not on the
study machinery either: its axes have no joint-1 limits, which the restricted box needs.)

Another plant: ``--plant NAME`` runs that plant's boxes (today the pendubot's ``dfki``) and its
swing-up controllers (those registered for it: ``impulse``, ``fantoni``, ``trajopt``). Such a box names its
rules, which score it: each controller runs from the box's one start (its ``initial_state``)
with the box's limits and rate, the box's ``[settings]`` for the box's controller and its own
defaults for any other; the criteria and score are :func:`dipc.dfki.evaluate`'s, the robustness
:func:`dipc.dfki.robustness` (v2, as dfki's harness defines it; its six sub-scores in the
Markdown). The files are the same (:data:`RULES_COLUMNS` the table's columns).
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import importlib.util
import io
import json
import math
import textwrap
import warnings
from pathlib import Path

import numpy as np

from .._util import outdir as _outdir
from .._version import __version__
from ..analysis import criteria as C
from ..analysis.metrics import to_jsonable
from ..boxes import NAMED_STARTS, RULES, Box
from ..boxes import load as load_box
from ..boxes import names as box_names
from ..core import registry
from ..errors import ConfigError, DipcWarning
from ..plants.dipc.params import PAPER
from ..scenario import _initial_state
from ..sim import check_run_size, runs
from ..sim.rig import Rig
from ..sim.trajectory import Trajectory
from . import dfki

#: the length of every benchmark run [s]
DURATION = 10.0
#: the seed of the random starts (and of any measurement noise a box asks for)
SEED = 20261217
#: random starts per box: the full benchmark and --quick
N_RANDOM, N_RANDOM_QUICK = 16, 2
#: the robustness sweep: each of these plant parameters alone over ±25 % of its value in 21
#: steps (the controller keeps the nominal model); b0 (0 in the paper) and g are not varied
ROBUST_PARAMS = ("m0", "m1", "m2", "l1", "l2", "d1", "d2", "I1", "I2")
ROBUST_SPAN, ROBUST_STEPS = 0.25, 21
#: the other robustness sweeps (as the dfki double_pendulum's robustness v2), each in
#: ROBUST_STEPS values: σ of the noise on the measured velocities (θ̇1, θ̇2 [rad/s]; ẋ a tenth
#: of it [m/s]), σ of the noise on both inputs [N, N·m], the actuators' response k of
#: τ ← τ + k·(τ_des − τ) per sample, the measurement delay [ms at the box's rate], and seeded
#: random push profiles (two kicks of the links' rates, σ 1 rad/s each, at times in 1–7 s)
ROBUST_OTHERS = {"velocity_noise": (0.0, 0.5), "input_noise": (0.0, 1.1),
                 "actuator_response": (0.1, 2.0), "delay_ms": (0.0, 40.0), "pushes": None}
#: the robustness score: the mean of the parameters' mean and of the other sweeps (six parts)
ROBUST_PARTS = ("parameters",) + tuple(ROBUST_OTHERS)
#: the leaderboard's columns, in order (the issue's), then the extra ones
COLUMNS = ("controller", "box", "runs", "success_rate", "swingup_time_median", "energy_median",
           "max_abs_u1", "max_abs_u2", "max_abs_x", "max_abs_th1_dev", "score", "robustness")
EXTRA_COLUMNS = ("input_cost_median", "integrated_abs_u1_median", "integrated_abs_u2_median",
                 "smoothness_u1_median", "smoothness_u2_median",
                 "velocity_cost_median", "step_time_us", "step_time_gross_us",
                 "solve_time_median", "skipped")
#: what each column is (the Markdown's legend)
COLUMN_DOCS = {
    "runs": "runs (starts of the box's set inside its limits)",
    "success_rate": "share of runs that end balanced (the plant's success test)",
    "swingup_time_median": "median swing-up time over the successful runs [s]",
    "energy_median": "median Σ|Δq·u| over the actuated coordinates, successful runs [J]",
    "max_abs_u1": "largest |u1| of any run [N]", "max_abs_u2": "largest |u2| of any run [N·m]",
    "max_abs_x": "largest cart travel |x| of any run [m]",
    "max_abs_th1_dev": "largest |θ1 − π/2| of any run [rad]",
    "score": "mean over runs of success·(1 − (1/5)·Σ tanh(π·cᵢ/nᵢ)) (0 for a failure)",
    "robustness": "mean of six shares of successful runs from the box's named starts, as the "
                  "dfki robustness v2: the plant parameters (each alone off by −25 … +25 %, 21 "
                  "steps, the controller keeping the nominal model; their mean), velocity noise, "
                  "input noise, actuator response, delay and push profiles (21 values each); "
                  "— with --quick",
    "input_cost_median": "median Σ uᵀu·Δt, successful runs [N²·s, (N·m)²·s]",
    "integrated_abs_u1_median": "median Σ|u1|·Δt, successful runs [N·s]",
    "integrated_abs_u2_median": "median Σ|u2|·Δt, successful runs [N·m·s]",
    "smoothness_u1_median": "median std(Δu1), successful runs [N]",
    "smoothness_u2_median": "median std(Δu2), successful runs [N·m]",
    "velocity_cost_median": "median Σ q̇ᵀq̇·Δt, successful runs",
    "step_time_us": "median compute time of one control step, the call's overhead taken off [µs]",
    "step_time_gross_us": "the same with the call (dipc.realtime's kernel call from Python) [µs]",
    "solve_time_median": "median over the starts of the time a planning controller took to "
                         "solve its plan (its `solve_time` metric; the time of the solve, also "
                         "when the plan came from its cache) [s]; — for one that plans nothing",
    "skipped": "starts of the set outside the box's limits (not run)",
}
#: the bar charts: column → (title, unit)
CHARTS = {"success_rate": ("success rate", ""), "swingup_time_median": ("swing-up time (median)", "s"),
          "energy_median": ("energy Σ|Δq·u| (median)", "J"), "max_abs_u1": ("max |u1|", "N"),
          "max_abs_u2": ("max |u2|", "N·m"), "max_abs_x": ("max cart travel |x|", "m"),
          "max_abs_th1_dev": ("max |θ1 − π/2|", "rad"),
          "input_cost_median": ("input cost Σuᵀu·Δt (median)", ""),
          "integrated_abs_u1_median": ("∫|u1| dt (median)", "N·s"),
          "integrated_abs_u2_median": ("∫|u2| dt (median)", "N·m·s"),
          "smoothness_u1_median": ("smoothness std(Δu1) (median)", "N"),
          "smoothness_u2_median": ("smoothness std(Δu2) (median)", "N·m"),
          "velocity_cost_median": ("velocity cost Σq̇ᵀq̇·Δt (median)", ""),
          "step_time_us": ("compute time per step", "µs"), "score": ("score", "")}
MANIFEST = "benchmark.json"


# --------------------------------------------------------------------------- choosing

def _serves(name: str, plant: str) -> bool:
    """A swing-up controller of ``plant``: the DIPC's are registered for the DIPC first (made
    for it: ``trajopt`` also serves the pendubot; ``impulse``, made for any chain, names the
    pendubot first); another plant's name that plant among theirs (those registered for any
    plant are not swing-ups)."""
    serves = registry.controller_plants(name)
    return serves[0] == "dipc" if plant == "dipc" and serves else plant in (serves or ())


def swingup_controllers(plant: str = "dipc") -> tuple[str, ...]:
    """The registered swing-up controllers of ``plant`` (:func:`_serves`; the benchmark's
    default), less those whose optional packages are not installed (:func:`missing_packages`)."""
    return tuple(n for n in registry.controllers() if _serves(n, plant) and not missing_packages(n))


def missing_packages(name: str) -> tuple[str, ...]:
    """The modules a controller's settings class names in its ``requires`` (an optional
    extra's packages, e.g. ``trajopt``'s casadi) that cannot be imported here."""
    cls = registry.controller_settings(name)
    return tuple(m for m in getattr(cls, "requires", ()) if importlib.util.find_spec(m) is None)


def check_controllers(names, plant: str = "dipc") -> tuple[str, ...]:
    """Registry names, each serving ``plant`` (unknown ones refused with a suggestion)."""
    names = tuple(names) if names else swingup_controllers(plant)
    if not names:
        raise ConfigError(f"controllers: none registered for the {plant}")
    for n in names:
        try:
            registry.check_pair(plant, n)
        except ConfigError as exc:
            raise ConfigError(f"--controllers: {exc}") from None
    if len(set(names)) != len(names):
        raise ConfigError(f"--controllers = {','.join(names)}: must name each controller once")
    return names


def check_boxes(args, plant: str = "dipc") -> tuple[Box, ...]:
    """Boxes by name or file (default: every shipped box of ``plant``; of another plant, those
    that name rules: a profile such as dfki_c1_measured is a rig, not a benchmark), each of that
    plant; a box of another plant than the DIPC must name its rules (their criteria score it)."""
    shipped = tuple(n for n in box_names(plant) if plant == "dipc" or load_box(n).rules)
    if not args and not shipped:
        raise ConfigError(f"--plant = {plant!r}: no shipped box is a box of the {plant} "
                          "with rules (give --boxes FILE)")
    boxes = tuple(load_box(a, "--boxes") for a in (args or shipped))
    seen = [b.name for b in boxes]
    for i, b in enumerate(boxes):
        twin = next((o for o in boxes[:i] if o.name == b.name), None)
        if twin is not None and twin.source != b.source:
            raise ConfigError(f"--boxes: {twin.source} and {b.source} are both named "
                              f"{b.name!r} (a box is named by its file's stem, and the "
                              "benchmark keeps its results under that name): rename one")
    if len(set(seen)) != len(seen):
        raise ConfigError(f"--boxes = {','.join(seen)}: must name each box once")
    for b in boxes:
        if (b.plant or "dipc") != plant:
            raise ConfigError(f"--boxes: box {b.name!r} is a box of the {b.plant or 'dipc'}: "
                              f"must be a box of the {plant} (choose it with --plant "
                              f"{b.plant or 'dipc'})")
        if b.plant is not None and b.rules not in RULES:
            raise ConfigError(f"--boxes: box {b.name!r} names no rules: a box of the {b.plant} "
                              "must set rules = " + " or ".join(repr(r) for r in RULES)
                              + " (their criteria score its runs)")
        rec = b.sim.get("record_every", 1)
        if rec != 1:
            raise ConfigError(f"--boxes: box {b.name!r} sets sim.record_every = {rec}: must be 1 "
                              "in a benchmark (its criteria need every sample)")
        try:   # its settings and the size of its runs, before any run
            check_run_size(b.duration or DURATION, b.sim_config(), sim_prefix="sim.")
        except ConfigError as exc:
            raise ConfigError(f"--boxes: box {b.name!r}: {exc}") from None
    return boxes


def load_starts(path) -> dict:
    """A starts file: TOML with one ``name = [x, xd, th1, th1d, th2, th2d]`` per start (numbers
    or expressions of pi), e.g. ``paper = [0, 0, 1.45, 0, "-2*pi/3", 0]``."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"--starts = {str(path)!r}: must be an existing TOML file "
                          f"({'a folder' if p.is_dir() else 'no such file'})")
    try:
        data = tomllib.loads(p.read_bytes().decode("utf-8-sig"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError(f"--starts = {str(path)!r}: not a TOML file ({exc})") from None
    if not data:
        raise ConfigError(f"--starts = {str(path)!r}: must hold at least one start "
                          "(name = [x, xd, th1, th1d, th2, th2d])")
    out = {}
    for name, v in data.items():
        try:
            out[name] = _initial_state(v)
        except ConfigError as exc:
            raise ConfigError(f"--starts {path}: {str(exc).replace('initial_state', name, 1)}") from None
    return out


def start_set(box: Box, n_random: int, seed: int = SEED, named: dict | None = None):
    """(names, (n, 6) starts, skipped names) of ``box``: its named starts (or ``named``, a
    starts file's) and ``n_random`` seeded random starts at rest with θ1, θ2 uniform in the
    box's ranges; starts outside the box's limits are skipped."""
    if named is None:
        named = {k: NAMED_STARTS[k] for k in box.starts}
    rng = np.random.default_rng(seed)
    th1 = rng.uniform(*box.random_th1, size=n_random)
    th2 = rng.uniform(*box.random_th2, size=n_random)
    every = [*((k, tuple(s)) for k, s in named.items()),
             *((f"random{i:02d}", (0.0, 0.0, float(a), 0.0, float(b), 0.0))
               for i, (a, b) in enumerate(zip(th1, th2, strict=True)))]
    kept = [(k, s) for k, s in every if box.inside(s)]
    skipped = [k for k, s in every if not box.inside(s)]
    return [k for k, _ in kept], np.array([s for _, s in kept], dtype=float).reshape(-1, 6), skipped


# --------------------------------------------------------------------------- running one cell

def _declared(name: str) -> set:
    """The names of the settings a controller declares (its settings class's fields)."""
    cls = registry.controller_settings(name)
    return {f.name for f in dataclasses.fields(cls)} if cls is not None else set()


def _limits_settings(name: str, lim: dict) -> dict:
    """The box's input limits as the controller's own settings, where it declares them."""
    fields = _declared(name)
    out = {}
    if {"u1_max", "u2_max"} <= fields:
        out.update(u1_max=lim["u1_max"], u2_max=lim["u2_max"])
    elif "u_max" in fields:
        out["u_max"] = (lim["u1_max"], lim["u2_max"])
    if "rail_max" in fields:   # a planner keeps the rail and link 1's range too
        out["rail_max"] = lim["rail"]
    if {"th1_min", "th1_max"} <= fields:
        out.update(th1_min=lim["th1_limits"][0], th1_max=lim["th1_limits"][1])
    return out


def _start_settings(name: str, starts) -> dict:
    """Each run's start as the controller's ``plan_start`` setting, where it declares one (a planner
    plans from it)."""
    return {"plan_start": np.asarray(starts, dtype=float)} if "plan_start" in _declared(name) else {}


def _run_batch(name: str, box: Box, starts, duration: float, seed: int, extra=None,
               record: bool = True):
    """(batch result, with every sample unless not ``record``; the controller object) of one
    cell. ``extra``: per-run settings on top of the box's (a robustness sweep's). The box's rig
    acts on every controller; its ``[settings]`` on its ``controller``. A box under rules: its
    rate, substeps and input limits, :func:`_rules_settings`."""
    sim = box.sim_config()
    if box.rules is not None:
        pl, params, own = registry.plant(box.plant), _rules_params(box), _rules_settings(name, box)
        kw = dict(params=params, u_max=list(sim.u_max_array(pl)))
    else:
        pl, params, own = registry.plant("dipc"), None, _limits_settings(name, box.limits())
        lo, hi = sim.th1_limits
        joints = {"joint1": (lo, hi)} if (math.isfinite(lo) or math.isfinite(hi)) else {}
        kw = dict(u_max=(sim.u1_max, sim.u2_max), rail=sim.rail, joint_limits=joints,
                  noise_std=list(sim.noise_std), delay=sim.delay, rig=sim.rig)
        kw.update(extra or {})
    mine = dict(box.settings) if box.rules is None and box.controller == name else {}
    # the controller that runs (its step is timed): the box's settings, all but each run's start
    ctrl = runs.build_controller(pl, name, {**own, **mine}, params=params,
                                 control_rate=sim.control_rate)
    if box.rules is None:   # each run's start for a planner, the box's settings for its controller
        own.update(_start_settings(name, starts))
        own.update(mine)
    r = runs.simulate_many_plant(starts, duration, plant=pl.name, controller=name, seed=seed,
                                 trajectories=1 if record else None, control_rate=sim.control_rate,
                                 substeps=sim.substeps, **kw, **own)
    return r, ctrl


def records(r, mode_names, box: Box, controller: str, plant_name: str = "dipc"):
    """The batch result's runs as :class:`~dipc.Trajectory` records (finite samples only)."""
    pl = registry.plant(plant_name)
    out = []
    for i in range(r["t"].shape[0]):
        n = int(np.sum(np.isfinite(r["t"][i])))
        modes = np.nan_to_num(np.asarray(r["modes"][i][:n], dtype=float), nan=-1).astype(np.int64)
        out.append(Trajectory(
            t=np.array(r["t"][i][:n]), states=np.array(r["states"][i][:n]),
            inputs=np.array(r["inputs"][i][:n]), modes=modes, mode_names=tuple(mode_names),
            scenario={"plant": plant_name, "state_names": list(pl.state.names),
                      "input_names": list(pl.inputs.names), "controller": {"kind": controller},
                      "box": box.name, "sim": {"record_every": 1}},
            stop_reason=str(r["stop_reason"][i])))
    return out


def run_cell(name: str, box: Box, names, starts, duration: float = DURATION, seed: int = SEED,
             time_steps: bool = True):
    """Every run of one (controller, box): (rows of per-run criteria, {start name: record} of
    the paper's start if it is in the set). Each row holds the criteria, the score, the loop's
    own success verdict (``loop_success``) and the compute time per step."""
    if len(starts) == 0:
        return [], {}
    r, ctrl = _run_batch(name, box, starts, duration, seed)
    recs = records(r, getattr(ctrl, "mode_names", ("open_loop",)), box, name, box.plant or "dipc")
    norms = C.normalizations()
    rules_params = _rules_params(box) if box.rules is not None else None
    rows = []
    for i, (start, traj) in enumerate(zip(names, recs, strict=True)):
        if rules_params is not None:   # scored by dipc.dfki's criteria
            crit = dfki.evaluate(traj, rules_params)
            crit.update(smoothness_u1=crit["smoothness"], max_abs_u_u1=crit["max_abs_tau1"])
        else:
            crit = C.evaluate(traj, success_test=box.success)
            crit.update(score=C.score(crit, norms=norms), solve_time=float(
                r["solve_time"][i]) if "solve_time" in r else math.nan)
        row = {"start": start, "initial_state": [float(v) for v in starts[i]],
               "stop_reason": traj.stop_reason, "loop_success": bool(r["success"][i]), **crit,
               "step_time": math.nan, "step_time_gross": math.nan}
        if time_steps:   # the controller's compute time per step
            ctrl.reset()
            st = C.step_time(ctrl, traj, repeat=2)
            row.update(step_time=st["net"], step_time_gross=st["gross"])
        rows.append(row)
    keep = {n: t for n, t in zip(names, recs, strict=True) if n == _figure_start(box)}
    return rows, keep


def _robust_runs(sweep: str, box: Box, starts, seed: int):
    """(initial states, per-run settings) of one robustness sweep: ROBUST_STEPS values, each
    from every start; a parameter's values in ``plant_<p>``, the others in the simulator's
    noise, rig, delay and pushes (added to the box's own)."""
    sim = box.sim_config()
    n_st = len(starts)
    x0 = np.tile(starts, (ROBUST_STEPS, 1))
    if sweep in ROBUST_PARAMS:
        factors = np.linspace(1 - ROBUST_SPAN, 1 + ROBUST_SPAN, ROBUST_STEPS)
        return x0, {f"plant_{sweep}": list(np.repeat(factors * getattr(PAPER, sweep), n_st))}
    base = sim.rig or Rig()
    if sweep == "pushes":
        rng = np.random.default_rng([seed, 3])
        lists = []
        for _ in range(ROBUST_STEPS):
            kicks = [(float(t), (0.0, 0.0, 0.0, float(rng.normal()), 0.0, float(rng.normal())))
                     for t in np.sort(rng.uniform(1.0, 7.0, 2))]
            lists += [kicks] * n_st
        return x0, {"pushes": lists}
    v = np.repeat(np.linspace(*ROBUST_OTHERS[sweep], ROBUST_STEPS), n_st)
    if sweep == "velocity_noise":
        return x0, {"noise_std": np.asarray(sim.noise_std, dtype=float)
                    + np.outer(v, (0.0, 0.1, 0.0, 1.0, 0.0, 1.0))}
    if sweep == "input_noise":
        return x0, {"rig": [base.replace(input_noise_std=(float(a), float(a))) for a in v]}
    if sweep == "actuator_response":   # (it replaces a box's lag: one model of the actuator)
        return x0, {"rig": [base.replace(actuator_lag=(0.0,), actuator_response=(float(a),)) for a in v]}
    return x0, {"delay": [int(round(a * 1e-3 * sim.control_rate)) for a in v]}


def run_robustness(name: str, box: Box, starts, duration: float = DURATION, seed: int = SEED) -> dict:
    """The robustness sub-scores of one (controller, box): for each sweep of
    :data:`ROBUST_PARAMS` and :data:`ROBUST_OTHERS` (:func:`_robust_runs`) the share of
    successful runs (the plant's success test on the final state) from each of ``starts``.
    Returns {sweep: share}, ``"parameters"`` (the parameters' mean) and ``"robustness"``, the
    mean of :data:`ROBUST_PARTS`. A box under rules is refused: its sweeps are dfki's
    (:func:`dipc.dfki.robustness`), with the rules' parameters, not the DIPC's."""
    if box.rules is not None:
        raise ConfigError(f"box: {box.name!r} is under rules ({box.rules}): its robustness is "
                          "dipc.dfki.robustness; run_robustness takes a box without rules")
    starts = np.asarray(starts, dtype=float).reshape(-1, 6)
    if len(starts) == 0:
        return {"robustness": math.nan}
    out = {}
    for sweep in ROBUST_PARAMS + tuple(ROBUST_OTHERS):
        x0, extra = _robust_runs(sweep, box, starts, seed)
        with warnings.catch_warnings():   # e.g. d1 at l1: the centre of mass at the joint
            warnings.simplefilter("ignore", DipcWarning)
            r, _ = _run_batch(name, box, x0, duration, seed, extra=extra, record=False)
        if box.success == "held":   # caught and held to the end (the studies' outcomes)
            from ..studies.runner import outcomes

            out[sweep] = float(np.mean(outcomes(r["success"], r["t_catch"], r["stop_reason"])
                                       != "failed"))
        else:
            out[sweep] = float(np.mean(r["success"]))
    out["parameters"] = float(np.mean([out[p] for p in ROBUST_PARAMS]))
    out["robustness"] = float(np.mean([out[p] for p in ROBUST_PARTS]))
    return out


# --------------------------------------------------------------------------- a box's rules

#: the leaderboard's columns of a box under rules (dfki's: their criteria, each a median over
#: the successful runs as the DIPC's, their score and robustness v2; the row keys are the DIPC
#: leaderboard's where the criterion is the same, of input 1 = τ1)
RULES_COLUMNS = ("controller", "box", "runs", "success_rate", "swingup_time_median",
                 "energy_median", "input_cost_median", "smoothness_u1_median",
                 "velocity_cost_median", "max_abs_u1", "score", "robustness", "step_time_us")
RULES_DOCS = {
    "success_rate": "share of runs the rules call a success (dfki: the tip above 0.9·(l1 + l2) "
                    "from some time to the end; dipc.dfki.tip_success)",
    "swingup_time_median": "median swing-up time (the start of that last stretch) [s]",
    "energy_median": "median Σ|Δθ1·τ1|, successful runs [J]",
    "input_cost_median": "median Σ τ1²·Δt, successful runs [(N·m)²·s]",
    "smoothness_u1_median": "median std(Δτ1), successful runs [N·m]",
    "velocity_cost_median": "median Σ (θ̇1² + θ̇2²)·Δt, successful runs [rad²/s]",
    "max_abs_u1": "largest |τ1| of any run [N·m]",
    "score": "the rules' score: success·(1 − (1/5)·Σ tanh(π·cᵢ/nᵢ)) with dfki's nᵢ "
             "(dipc.dfki.NORMS)",
    "robustness": "dfki robustness v2 (dipc.dfki.robustness): the mean of its six sweeps' "
                  "sub-scores; — with --quick",
}


def _rules_params(box: Box):
    return registry.plant(box.plant).preset(dfki.PRESET)


def _rules_settings(name: str, box: Box) -> dict:
    """A controller's settings in a box under rules: the box's [settings] for its controller,
    else the controller's own defaults (the rules' limits act in the loop); a controller that
    declares ``u1_max`` … (a planner: ``trajopt``) is given the rules' input limits too."""
    fields = _declared(name)
    lim = box.sim_config().u_max_array(runs.resolve_plant(box.plant))
    own = {f"u{i + 1}_max": float(v) for i, v in enumerate(lim)
           if f"u{i + 1}_max" in fields and math.isfinite(v)}
    return {**own, **(dict(box.settings) if box.controller == name else {})}


# --------------------------------------------------------------------------- the leaderboard

def _stat(rows, key, only_success=True, of=np.median):
    """The median (or ``of``, e.g. ``max``) of a criterion over the (successful) runs that
    have it."""
    v = [r[key] for r in rows if (r["success"] or not only_success) and r.get(key) is not None
         and math.isfinite(r[key])]
    return float(of(v)) if v else math.nan


def leaderboard_row(controller: str, box: str, rows: list, skipped: int = 0,
                    robustness: float = math.nan) -> dict:
    """One leaderboard row from a cell's per-run rows (:data:`COLUMN_DOCS` says what each is)."""
    n = len(rows)
    return {"controller": controller, "box": box, "runs": n,
           "success_rate": float(np.mean([r["success"] for r in rows])) if n else math.nan,
           **{f"{k}_median": _stat(rows, k) for k in ("swingup_time", "energy", "input_cost",
                                                      "smoothness_u1", "smoothness_u2",
                                                      "velocity_cost")},
           **{c: _stat(rows, k, False, max) for c, k in (
               ("max_abs_u1", "max_abs_u_u1"), ("max_abs_u2", "max_abs_u_u2"),
               ("max_abs_x", "max_cart_travel"), ("max_abs_th1_dev", "max_th1_dev"))},
           "score": float(np.mean([r["score"] for r in rows])) if n else math.nan,
           "robustness": robustness,
           **{f"integrated_abs_u{j}_median": _stat(rows, f"integrated_abs_u_u{j}") for j in (1, 2)},
           **{f"{k}_us": 1e6 * _stat(rows, k, False) for k in ("step_time", "step_time_gross")},
           "solve_time_median": _stat(rows, "solve_time", only_success=False),
           "skipped": skipped}


def _cell(v, col: str) -> str:
    if isinstance(v, str):
        return v
    if isinstance(v, (int, np.integer)) and not isinstance(v, bool):
        return str(int(v))
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "—"
    if col == "success_rate":
        return f"{100 * v:.0f} %"
    return f"{v:.4g}"


def _part(v: dict, key: str) -> str:
    x = v.get(key, math.nan)
    return "—" if not isinstance(x, (int, float)) or not math.isfinite(x) else f"{x:.2f}"


def leaderboard_csv(table: list) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    cols = COLUMNS + EXTRA_COLUMNS
    w.writerow(cols)
    for row in table:
        w.writerow(["" if (isinstance(row[c], float) and math.isnan(row[c])) else
                    (f"{row[c]:.6g}" if isinstance(row[c], float) else row[c]) for c in cols])
    return buf.getvalue()


def _md_table(heads, rows) -> list:
    """A Markdown table: the first column left-aligned, the others right-aligned."""
    return ["| " + " | ".join(heads) + " |", "|---|" + "---:|" * (len(heads) - 1),
            *("| " + " | ".join(map(str, r)) + " |" for r in rows)]


def _robustness_table(rob: dict, parts, mean: bool = True) -> list:
    """Each controller's robustness sub-scores ``parts`` (and their mean ``robustness``)."""
    return _md_table(["controller", *parts] + (["robustness"] if mean else []),
                     ([c, *(_part(v, p) for p in parts)]
                      + ([f"{v['robustness']:.3f}"] if mean else []) for c, v in rob.items()))


def leaderboard_md(table: list, info: dict) -> str:
    """The leaderboard as Markdown: one table per box, the command, the legend."""
    lines = ["# dipc benchmark: leaderboard", "",
             f"Made by `{info['command']}` (dipc {__version__}); {info['duration']:g} s per run, "
             f"random starts seed {info['seed']}.", ""]
    ruled = any(b.get("rules") for b in info["boxes"])
    for box in info["boxes"]:
        cols = RULES_COLUMNS[2:] if box.get("rules") else COLUMNS[2:] + EXTRA_COLUMNS[:-1]
        rows = [r for r in table if r["box"] == box["name"]]
        lines += [f"## {box['name']}: {box['limits']}", "",
                  f"Starts: {box['starts']}" + (f"; skipped (outside the limits): "
                                                f"{box['skipped']}" if box["skipped"] else ""), "",
                  *([("Success in this box: **held** — the run lasts and ends in its catch "
                      "controller's mode (the plant cannot settle into the success region: "
                      "the box's docs say why); the swing-up time is the start of that last "
                      "catch."), ""] if box.get("success") == "held" else []),
                  *_md_table(["controller", *cols],
                             ([r["controller"], *(_cell(r[c], c) for c in cols)] for r in rows)),
                  ""]
        rob = {k[0]: v for k, v in info.get("robustness", {}).items()
               if k[1] == box["name"] and math.isfinite(v.get("robustness", math.nan))}
        if rob and box.get("rules"):   # robustness v2: each sweep's sub-score and their mean
            missing = {m for v in rob.values() for m in v.get("model_parameters_missing") or ()}
            lines += ["Robustness v2 (dipc.dfki.robustness, as dfki's harness runs it): each "
                      "sweep's share of grid values that pass, and their mean:", "",
                      *_robustness_table(rob, dfki.SWEEPS), "", "Model sweep: parameters not "
                      "run (the plant lacks their fields): " + (", ".join(sorted(missing))
                                                                or "none") + ".", ""]
        elif rob:
            lines += ["Robustness: share of successful runs from the box's named starts under "
                      "each sweep (21 values each; the parameters: one at a time off by "
                      f"±{100 * ROBUST_SPAN:g} %, the controller keeping the nominal model), and "
                      "their mean over the six parts:", "", *_robustness_table(rob, ROBUST_PARTS),
                      "", "The parameters one by one:", "",
                      *_robustness_table(rob, ROBUST_PARAMS, mean=False), ""]
    lines += ["## Columns", ""]
    docs, cols = ({**COLUMN_DOCS, **RULES_DOCS}, RULES_COLUMNS[2:]) if ruled else (
        COLUMN_DOCS, COLUMNS[2:] + EXTRA_COLUMNS)
    lines += [f"* `{c}`: {docs[c]}" for c in cols] + [""]   # a column without a doc: a KeyError
    if not ruled:
        lines.append("Score normalizations nᵢ (dipc.criteria.normalizations): "
                     + ", ".join(f"{k} {v:.4g}" for k, v in C.normalizations().items()) + ".")
    lines += ["Compute time: the controller's compiled step replayed on every run's recorded "
              "states through dipc.realtime, minus the same replay of a step that computes "
              "nothing (dipc.criteria.step_time).", ""]
    return "\n".join(lines)


# --------------------------------------------------------------------------- figures

def bar_charts(table: list, folder: Path, columns=None) -> list[Path]:
    """One bar chart per criterion of :data:`CHARTS` (those among ``columns`` if given): boxes
    along x, one bar per controller."""
    from ..analysis.plot import _new_figure, save_figure

    boxes = list(dict.fromkeys(r["box"] for r in table))
    ctrls = list(dict.fromkeys(r["controller"] for r in table))
    width = 0.8 / max(1, len(ctrls))
    written = []
    for col in CHARTS if columns is None else [c for c in CHARTS if c in columns]:
        title, unit = CHARTS[col]
        fig = _new_figure((2.4 + 1.5 * len(boxes), 3.2), layout="constrained")
        ax = fig.add_subplot()
        for k, c in enumerate(ctrls):
            vals = [next((r[col] for r in table if r["box"] == b and r["controller"] == c),
                         math.nan) for b in boxes]
            x = np.arange(len(boxes)) + (k - (len(ctrls) - 1) / 2) * width
            bars = ax.bar(x, np.nan_to_num(vals, nan=0.0), width, label=c)
            for xi, v, bar in zip(x, vals, bars, strict=True):
                ax.annotate("n/a" if not math.isfinite(v) else _cell(v, col),
                            (xi, bar.get_height()), ha="center", va="bottom", fontsize=7)
        ax.set_xticks(np.arange(len(boxes)), boxes)
        ax.set_title(title)
        ax.set_ylabel(unit)
        if col in ("success_rate", "score"):
            ax.set_ylim(0, 1.12)
        else:
            ax.margins(y=0.15)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        written.append(save_figure(fig, folder / f"{col}.png", dpi=110, overwrite=True))
    return written


def _overlay(trajs: dict, tag, panels, size, title: str, path: Path) -> Path:
    """The runs of ``trajs`` overlaid, each labelled ``tag(name, traj)``: a panel per (label,
    ``"states"`` or ``"inputs"``, column, wrapped, [(y, line style)] drawn over the runs); a
    wrapped angle is NaN at each wrap, so a line does not cross the panel there."""
    from ..analysis.plot import _new_figure, save_figure, wrap_angle

    fig = _new_figure(size, layout="constrained")
    axes = fig.subplots(len(panels), 1, sharex=True)
    tags = {name: tag(name, traj) for name, traj in trajs.items()}
    for ax, (label, array, col, wrapped, lines) in zip(axes, panels, strict=True):
        for name, traj in trajs.items():
            y = getattr(traj, array)[:, col]
            if wrapped:
                y = wrap_angle(y)
                y[1:][np.abs(np.diff(y)) > np.pi] = np.nan
            ax.plot(traj.t, y, lw=0.9, label=tags[name])
        for y, style in lines:
            ax.axhline(y, **style)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(title, fontsize=9)
    return save_figure(fig, path, dpi=110, overwrite=True)


def _dotted(*values) -> list:
    """The finite ones of ``values`` as dotted lines (a limit)."""
    return [(b, dict(color="k", ls=":", lw=0.8)) for b in values if math.isfinite(b)]


def paper_start_figure(trajs: dict, box: Box, path: Path) -> Path:
    """The paper's start run by every controller in ``box``, overlaid: x, θ1, θ2, u1, u2."""
    lim = box.limits()
    rail, u1, u2 = lim["rail"], lim["u1_max"], lim["u2_max"]
    panels = (("x [m]", "states", 0, False, _dotted(-rail, rail)),
              ("θ1 [rad]", "states", 2, False,
               _dotted(*lim["th1_limits"]) + [(math.pi / 2, dict(color="grey", lw=0.6))]),
              ("θ2 wrapped [rad]", "states", 4, True, []),
              ("u1 [N]", "inputs", 0, False, _dotted(-u1, u1)),
              ("u2 [N·m]", "inputs", 1, False, _dotted(-u2, u2)))

    def tag(name, traj):
        crit = C.evaluate(traj, success_test=box.success)   # the box's own test
        held = " (held)" if box.success == "held" else ""
        return (f"{name}: swing-up{held} {crit['swingup_time']:.2f} s" if crit["success"]
                else f"{name}: failed ({traj.stop_reason})")

    note = "" if box.text() == "no limits" else " (dotted: the limits)"
    desc = textwrap.fill(f"{box.text()}{note}", 110)   # a rig's description is long
    return _overlay(trajs, tag, panels, (8.0, 9.0),
                    f"the paper's start (34) in the box {box.name!r}\n{desc}", path)


def _figure_start(box: Box) -> str:
    """The start whose runs a box's figure overlays: the paper's (34), a box under rules its one."""
    return "start" if box.rules is not None else "paper"


def _start_png(box: Box) -> str:
    """The file of a box's start figure in ``figures/``: ``paper_start_BOX``, under rules ``start_BOX``."""
    return f"{'' if box.rules is not None else 'paper_'}start_{box.name}.png"


def start_figure(trajs: dict, box: Box, path: Path) -> Path:
    """A box of another plant: its start run by every controller, overlaid: each coordinate
    (angles wrapped) and each input, the rules' success in each label."""
    pl, params = registry.plant(box.plant), _rules_params(box)
    st, ins = pl.state, pl.inputs
    panels = [(f"{st.names[j]} [{st.units[j]}]", "states", j, st.angles[j], [])
              for j in range(0, pl.n_state, 2)]
    panels += [(f"{ins.names[j]} [{ins.units[j]}]", "inputs", j, False, _dotted(-u, u))
               for j, u in enumerate(box.sim_config().u_max_array(pl))]

    def tag(name, traj):
        ok, t_up = dfki.tip_success(traj, params)
        return f"{name}: swing-up {t_up:.2f} s" if ok else f"{name}: failed"

    return _overlay(trajs, tag, panels, (8.0, 2.0 * len(panels)),
                    f"the start of the box {box.name!r}\n{box.text()}", path)


# --------------------------------------------------------------------------- the folder

def _key(controller: str, box: Box, names, starts, duration, seed, time_steps) -> str:
    data = {"dipc": __version__, "controller": controller, "box": box.sim,
            "box_duration": box.duration, "starts": list(names),
            "states": np.asarray(starts).round(15).tolist(), "duration": duration, "seed": seed,
            "time_steps": time_steps}
    if box.rules is not None:   # its plant, rules, settings and the rules' parameters and sweeps
        data.update(plant=box.plant, rules=box.rules, settings=box.settings,
                    initial_state=box.initial_state, params=_rules_params(box).as_dict(),
                    sweeps=repr((dfki.SWEEPS, dfki.MODEL_GRID, dfki.PERTURBATION,
                                 dfki.ROBUST_TOL)))
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()


#: the manifest's keys that make a leaderboard: another benchmark into the folder would
#: replace it
_SETTINGS = ("controllers", "boxes", "quick", "starts_file")


def _outputs(ctrls, bxs, quick: bool) -> list[str]:
    """Every file a benchmark of these controllers and boxes writes (relative to its folder)."""
    out = [MANIFEST, "leaderboard.csv", "leaderboard.md", *(f"figures/{c}.png" for c in CHARTS)]
    for b in bxs:
        out.append(f"figures/{_start_png(b)}")
        for c in ctrls:
            out += [f"runs/{c}--{b.name}{tail}" for tail in
                    (".json", f"--{_figure_start(b)}.npz") + (() if quick else ("--robustness.json",))]
    return out


def _some(names, n: int = 3) -> str:
    more = f" and {len(names) - n} more" if len(names) > n else ""
    return ", ".join(names[:n]) + more


def _read_json(path: Path, force: bool, damaged: str) -> dict | None:
    """A JSON object the benchmark wrote; a damaged one is None with ``force``, else refused
    with ``damaged`` (its ``{why}`` filled in)."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        if not isinstance(data, dict):
            raise ValueError(f"a JSON {type(data).__name__}, not an object")
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        if force:
            return None
        why = " ".join(str(getattr(exc, "strerror", None) or exc).split())[:120]
        raise ConfigError(damaged.replace("{why}", why)) from None
    return data


def _open_folder(out: Path, force: bool, manifest: dict, outputs) -> None:
    """A new or empty folder, one an earlier benchmark of the same settings wrote (its
    manifest), or (``force``) one of another benchmark or a folder of other files, none of
    which the benchmark's files would replace; anything else is refused (a file: by
    :func:`dipc._util.outdir.check_folder` before)."""
    if not out.is_dir():
        return
    if not (out / MANIFEST).exists() and not (out / MANIFEST).is_symlink():
        foreign = sorted(p.name for p in out.iterdir() if not _outdir.is_own_file(p.name))
        if foreign and not force:
            raise ConfigError(f"--out = {str(out)!r}: is not a benchmark's folder (no {MANIFEST}, "
                              f"but it holds {_some(foreign)}): must be a new or "
                              "empty folder, or pass --force to write into it (a benchmark "
                              "never deletes files it did not write)")
        clash = [r for r in outputs if (out / r).exists() or (out / r).is_symlink()]
        if clash:
            raise ConfigError(f"--out = {str(out)!r}: holds {_some(clash)}, which no benchmark "
                              f"wrote (the folder has no {MANIFEST}): move "
                              f"{'it' if len(clash) == 1 else 'them'} away or choose "
                              "another folder (a benchmark never replaces files it did not "
                              "write, not with --force either)")
        return
    man = _read_json(out / MANIFEST, force, f"--out = {str(out)!r}: its {MANIFEST} is damaged "
                     "({why}): restore it, or pass --force to run the benchmark again into the "
                     "folder")
    if man is not None and man.get("kind") != "dipc benchmark":
        raise ConfigError(f"--out = {str(out)!r}: its {MANIFEST} is not a dipc benchmark's "
                          "(no kind = 'dipc benchmark'): must be a new folder or a benchmark's "
                          "(a benchmark never replaces files it did not write, not with --force)")
    if man is None or force:
        return
    other = [f"{k} {_show(man.get(k))} there, {_show(manifest[k])} now" for k in _SETTINGS
             if man.get(k) != manifest[k]]
    if other:
        raise ConfigError(f"--out = {str(out)!r}: holds the leaderboard of a benchmark of other "
                          f"settings ({'; '.join(other)}): choose another folder, or pass --force "
                          "to replace its leaderboard (its saved cells are reused where they "
                          "match)")


def _show(v) -> str:
    return ",".join(map(str, v)) if isinstance(v, list) else str(v)


def _load_cell(path: Path, key: str, force: bool):
    if not path.is_file():
        return None
    data = _read_json(path, force, f"--out: {path} is damaged ({{why}}): delete it to run its "
                      "cell again, or pass --force")
    if data is None or data.get("key") == key:
        return data
    if not force:
        raise ConfigError(f"--out: {path} holds results of other settings (another version, "
                          "box, start set, duration or --quick): choose a new folder, or pass "
                          "--force to run them again")
    return None


def _from_json(row: dict) -> dict:
    return {k: (math.nan if v is None else v) for k, v in row.items()}


def _robustness_cell(c, box, names, starts, duration, stem, force, say,
                     check_only: bool = False) -> dict | None:
    """The robustness of one cell from its file, or run (from the box's named starts) and saved
    (``check_only``: only refuse a file of other settings)."""
    keep = [i for i, n in enumerate(names) if not n.startswith("random")]
    rstarts = np.asarray(starts)[keep]
    path = stem.with_name(stem.name + "--robustness.json")
    key = _key(c, box, [names[i] for i in keep], rstarts, duration, SEED,
               [ROBUST_PARAMS, ROBUST_SPAN, ROBUST_STEPS, sorted(ROBUST_OTHERS.items())])
    data = _load_cell(path, key, force)
    if check_only:
        return None
    if data is not None:
        return _from_json(data["scores"])
    if box.rules is not None:   # v2's sub-scores, their mean, the model sweep's parameters not run
        v2 = dfki.robustness(c, _rules_params(box), duration, SEED, **_rules_settings(c, box))
        rob = {**{k: v2[k] for k in dfki.SWEEPS}, "robustness": v2["score"],
               **{k: v2.get(k, []) for k in ("model_parameters_missing",
                                             "model_parameters_skipped")}}
        say(f"  {c} in {box.name}: {box.rules} robustness v2 {rob['robustness']:.3g}")
    else:
        rob = run_robustness(c, box, rstarts, duration, SEED)
        say(f"  {c} in {box.name}: robustness {rob['robustness']:.3g} "
            f"({(len(ROBUST_PARAMS) + len(ROBUST_OTHERS)) * ROBUST_STEPS * len(rstarts)} runs)")
    _outdir.write_text(path, json.dumps({"key": key, "controller": c, "box": box.name,
                                         "starts": [names[i] for i in keep],
                                         "scores": to_jsonable(rob)},
                                        indent=1) + "\n", overwrite=True)
    return rob


def _plan(plant: str, controllers, boxes, starts_file, quick: bool, say):
    """(controllers, boxes, [(box, start names, starts, skipped, duration)]) of a benchmark,
    every choice checked."""
    if plant not in registry.plants():
        raise ConfigError(f"--plant = {plant!r}: must be one of " + ", ".join(registry.plants()))
    ctrls = check_controllers(controllers, plant)
    if not controllers:
        for n in registry.controllers():
            if _serves(n, plant) and missing_packages(n):
                say(f"  {n}: not run (needs {', '.join(missing_packages(n))}, not installed)")
    bxs = check_boxes(boxes, plant)
    if starts_file is not None and plant != "dipc":
        raise ConfigError(f"--starts: named DIPC starts; a box of the {plant} runs its rules' "
                          "start (leave --starts out)")
    named = load_starts(starts_file) if starts_file is not None else None
    n_random = N_RANDOM_QUICK if quick else N_RANDOM
    plan = []
    for box in bxs:
        if box.rules is not None:   # its one start (the rules' start), named "start"
            s = registry.plant(box.plant).start if box.initial_state is None else box.initial_state
            names, starts, skipped = ["start"], np.array([s], dtype=float), []
        else:
            names, starts, skipped = start_set(box, n_random, SEED, named)
        plan.append((box, names, starts, skipped, box.duration or DURATION))
    return ctrls, bxs, plan


def run_benchmark(out, controllers=None, boxes=None, starts_file=None, quick: bool = False,
                  force: bool = False, command: str = "dipc benchmark", say=print,
                  plant: str = "dipc") -> list:
    """Run (or resume) the benchmark into ``out``; returns the leaderboard rows.

    ``plant`` the plant whose boxes and controllers it runs; ``controllers`` registry names
    (default :func:`swingup_controllers` of the plant), ``boxes`` names or files (default every
    shipped box of the plant), ``starts_file`` a TOML of named starts (replacing the named
    starts of every DIPC box), ``quick``: :data:`N_RANDOM_QUICK` random starts per box instead
    of :data:`N_RANDOM` and no robustness sweep; a box of another plant: its rules' start."""
    ctrls, bxs, plan = _plan(plant, controllers, boxes, starts_file, quick, say)
    out = _outdir.check_folder(out, "--out")
    manifest = {"kind": "dipc benchmark", "dipc_version": __version__, "command": command,
                **({"plant": plant} if plant != "dipc" else {}),
                "controllers": list(ctrls), "boxes": [b.source for b in bxs], "quick": quick,
                "starts_file": None if starts_file is None else str(starts_file)}
    _open_folder(out, force, manifest, _outputs(ctrls, bxs, quick))
    with _outdir.folder_lock(out, field="--out"):
        for box, names, starts, _, duration in plan:   # refuse before anything is written
            for c in ctrls:
                stem = out / "runs" / f"{c}--{box.name}"
                _load_cell(stem.with_suffix(".json"), _key(c, box, names, starts, duration, SEED,
                                                           True), force)
                if not quick:
                    _robustness_cell(c, box, names, starts, duration, stem, force, say,
                                     check_only=True)
        for sub in ("runs", "figures"):   # never written through a link
            _outdir.refuse_links_below_lock(out / sub, "--out")
        out.mkdir(parents=True, exist_ok=True)
        _outdir.remove_temps(out)
        _outdir.write_text(out / MANIFEST, json.dumps(manifest, indent=2) + "\n", overwrite=True)
        (out / "runs").mkdir(exist_ok=True)
        (out / "figures").mkdir(exist_ok=True)
        table, box_info, paper_runs, robust = [], [], {}, {}
        for box, names, starts, skipped, duration in plan:
            box_info.append({"name": box.name, "limits": box.text(),
                             "starts": ", ".join(names) or "none",
                             "skipped": ", ".join(skipped), "success": box.success,
                             "rules": box.rules})
            for c in ctrls:
                stem = out / "runs" / f"{c}--{box.name}"
                rows = _cell_rows(c, box, names, starts, duration, stem, force, say)
                npz = stem.with_name(f"{stem.name}--{_figure_start(box)}.npz")
                if npz.is_file():
                    paper_runs.setdefault(box.name, {})[c] = Trajectory.load(npz)
                robust[(c, box.name)] = rob = ({"robustness": math.nan} if quick else
                                               _robustness_cell(c, box, names, starts, duration,
                                                                stem, force, say))
                table.append(leaderboard_row(c, box.name, rows, len(skipped), rob["robustness"]))
        info = {"command": command, "duration": DURATION, "seed": SEED, "boxes": box_info,
                "robustness": robust}
        _outdir.write_text(out / "leaderboard.csv", leaderboard_csv(table), overwrite=True)
        _outdir.write_text(out / "leaderboard.md", leaderboard_md(table, info), overwrite=True)
        bar_charts(table, out / "figures", None if plant == "dipc" else RULES_COLUMNS)
        for box in (b for b in bxs if b.name in paper_runs):   # the start figures of the runs kept
            (start_figure if box.rules is not None else paper_start_figure)(
                paper_runs[box.name], box, out / "figures" / _start_png(box))
    return table


def _cell_rows(c: str, box, names, starts, duration: float, stem: Path, force: bool,
               say) -> list:
    """One cell's rows: reused from ``stem``.json when its key matches, else run and written
    (with the figure start's record, ``stem--START``.npz)."""
    key = _key(c, box, names, starts, duration, SEED, True)
    data = _load_cell(stem.with_suffix(".json"), key, force)
    if data is not None:
        rows = [_from_json(r) for r in data["rows"]]
        say(f"  {c} in {box.name}: {len(rows)} runs reused")
        return rows
    rows, keep = run_cell(c, box, names, starts, duration, SEED)
    npz = stem.with_name(f"{stem.name}--{_figure_start(box)}.npz")
    if _figure_start(box) in keep:
        keep[_figure_start(box)].save(npz, overwrite=True)
    elif npz.is_file():   # ours, of the settings this cell replaces
        npz.unlink()
    _outdir.write_text(stem.with_suffix(".json"), json.dumps(
        {"key": key, "controller": c, "box": box.name, "duration": duration,
         "rows": to_jsonable(rows)},
        indent=1) + "\n", overwrite=True)
    say(f"  {c} in {box.name}: {sum(bool(r['success']) for r in rows)}/{len(rows)} runs balanced")
    return rows


__all__ = ["run_benchmark", "run_cell", "start_set", "swingup_controllers", "check_controllers",
           "check_boxes", "load_starts", "leaderboard_row", "leaderboard_md", "leaderboard_csv",
           "NAMED_STARTS", "COLUMNS", "EXTRA_COLUMNS", "DURATION", "SEED"]


# --------------------------------------------------------------------------- the command

def _split(values, option: str = "--controllers") -> tuple:
    """``--controllers a,b --controllers c`` as ``(a, b, c)``; an empty name is refused (an
    empty list would mean the default: every controller or box)."""
    out = []
    for v in values or ():
        names = [p.strip() for p in v.split(",")]
        if not all(names):
            raise ConfigError(f"{option} = {v!r}: must be names separated by commas, none empty")
        out += names
    return tuple(out)


def _command():
    import click

    from .._util.progress import Progress, wanted

    @click.command("benchmark", short_help="Every swing-up controller × box × start: a leaderboard.",
                   epilog="""\b
Examples:
  dipc benchmark --out bench --quick            # a few starts per box, under 2 minutes
  dipc benchmark --out bench                    # the full start set
  dipc benchmark --out bench --boxes paper,restricted --controllers albahkali
  dipc benchmark --out bench2 --boxes my_box.toml --starts my_starts.toml
  dipc benchmark --out pbench --plant pendubot  # the pendubot's controllers, dfki's rules
Writes DIR/leaderboard.csv, DIR/leaderboard.md, DIR/figures/*.png and DIR/runs/ (resumable).
Docs: docs/comparison.md.""")
    @click.option("--out", type=click.Path(file_okay=False, path_type=Path), metavar="DIR",
                  required=True, help="Output folder (new, empty, or an earlier benchmark's).")
    @click.option("--plant", default="dipc", show_default=True, metavar="NAME",
                  help="The plant whose boxes and swing-up controllers run (pendubot: its box "
                       "dfki, scored by dfki's criteria and robustness v2).")
    @click.option("--controllers", multiple=True, metavar="NAME[,NAME…]",
                  help="Controllers by registry name (default: the plant's swing-up "
                       "controllers; the dipc's, those registered for it alone: "
                       + ", ".join(swingup_controllers()) + ").")
    @click.option("--boxes", multiple=True, metavar="BOX[,BOX…]",
                  help="Boxes by name or TOML file (default: the plant's shipped boxes; the "
                       "dipc's: " + ", ".join(box_names("dipc")) + ").")
    @click.option("--starts", "starts_file", metavar="FILE",
                  help="TOML of named starts (name = [x, xd, th1, th1d, th2, th2d]) replacing the "
                       "named starts of every box (the random ones stay).")
    @click.option("--quick", is_flag=True,
                  help=f"{N_RANDOM_QUICK} random starts per box instead of {N_RANDOM}, and no "
                       "robustness sweep.")
    @click.option("--force", is_flag=True,
                  help="Run again cells whose saved results came from other settings, replace "
                       "the leaderboard of a benchmark of other settings, and write into a "
                       "folder that is not a benchmark's (never deleting or replacing a file "
                       "no benchmark wrote).")
    @click.option("--quiet", "-q", is_flag=True, help="Print nothing on success; no progress.")
    def benchmark(out, plant, controllers, boxes, starts_file, quick, force, quiet):
        """Run every controller × box × start and write a leaderboard with figures.

        One row per controller and box: success rate, swing-up time, energy, peak inputs, cart
        travel, link-1 excursion, the dfki-v2-style score and (not with --quick) the robustness
        in six parts as dfki's v2: each plant parameter ±25 %, velocity noise, input noise,
        actuator response, delay and pushes.
        """
        ctrls, bxs = _split(controllers, "--controllers"), _split(boxes, "--boxes")
        given = (("--plant", plant if plant != "dipc" else None), ("--controllers", ",".join(ctrls)),
                 ("--boxes", ",".join(bxs)), ("--starts", starts_file))
        parts = ["dipc benchmark", f"--out {out}"] + [f"{o} {v}" for o, v in given if v]
        parts += ["--quick"] * quick   # the command as given, in the manifest and the Markdown
        say = (lambda s: None) if quiet else click.echo
        with Progress("benchmark", wanted(quiet)):
            table = run_benchmark(out, ctrls or None, bxs or None, starts_file, quick, force,
                                  " ".join(parts), say, plant)
        if not quiet:
            for r in table:
                click.echo(f"{r['controller']:>12} {r['box']:<12} {r['runs']:>3} runs, "
                           f"success {_cell(r['success_rate'], 'success_rate')}, "
                           f"score {_cell(r['score'], 'score')}")
            click.echo(f"wrote {out / 'leaderboard.md'}, {out / 'leaderboard.csv'} and "
                       f"{out / 'figures'}/")

    return benchmark
