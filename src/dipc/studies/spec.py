"""Study files: parse and validate a TOML study into a :class:`StudySpec`.

A study file has up to six tables (see ``docs/studies.md`` for the whole language)::

    [study]            name, description, kind ("sweep" or "roa"), duration, seed,
                       chunk_size, metrics, sampling (default method of every sweep)
    [fixed]            values for every run: any axis, or the vectors start / lqr_q / lqr_r /
                       noise_std, the model preset ``model`` and ``noise_profile``
    [starts]           start states crossed with every sweep (sampling, n, seed, start_* axes)
    [[sweep]]          one block of runs each: name, sampling, n, seed, repeat, starts,
                       fixed = {…}, and its axes (``plant_m0 = {relative = [-0.5, 0.5], steps = 21}``)
    [summary]          what the report shows (heatmaps, group_by, maximize, threshold, scores)
    [roa]              the region-of-attraction study (kind = "roa")

Every mistake raises :class:`dipc.ConfigError` naming the key path, the value, what is allowed
and, for a misspelt key, the nearest valid one.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from .._util.values import toml_loads
from ..core.registry import plant as registered_plant
from ..errors import ConfigError, DipcError
from ..params import PARAM_FIELDS, PRESETS
from ..sim.batch import METRIC_KEYS
from ..sim.plant_scenario import default_preset
from ..sim.runs import build_controller
from .axes import DIPC_TABLE, FIXED_ONLY, AxisTable, table_for
from .builtin import BUILTIN

METHODS = ("grid", "random", "lhs")
#: the longest study name (it names the output folder: file systems allow 255 bytes)
MAX_NAME = 100
KINDS = ("sweep", "roa")

#: metric columns simulate_many gives (final_state expands to final_x … final_th2d)
BATCH_METRICS = METRIC_KEYS
#: names standing for several metrics
METRIC_GROUPS = {
    "times": ("t_pump_end", "t_balance"),
    "peaks": ("max_abs_u1", "max_abs_u2"),
    "travel": ("max_abs_x", "max_abs_x_before_balance"),
    "energy": ("energy_spent",),
    "all": BATCH_METRICS,
}
DEFAULT_METRICS = ("success", "t_pump_end", "t_balance", "maneuvers", "max_abs_u1",
                   "max_abs_u2", "max_abs_x", "stop_reason")

_TOP = ("study", "fixed", "starts", "sweep", "summary", "roa")
_STUDY = ("name", "description", "kind", "duration", "seed", "chunk_size", "metrics", "sampling",
          "plant", "controller")
_SWEEP = ("name", "sampling", "n", "seed", "repeat", "starts", "fixed")
_STARTS = ("sampling", "n", "seed")
_AXIS = ("values", "range", "relative", "offset", "steps", "log")
_SUMMARY = ("heatmaps", "group_by", "maximize", "threshold", "scores", "title")
_ROA = ("samples_on", "samples_inside", "level_min", "level_max", "rel_tol", "max_steps",
        "done_level", "variant")
_VARIANT = ("name", "lqr_design", "control_rate", "substeps", "u1_max", "u2_max", "rail",
            "lqr_q", "lqr_r", "model", "stay_below") + tuple(f"plant_{p}" for p in PARAM_FIELDS)


# ---- errors ---------------------------------------------------------------------------------

def spec_error(path: str, value, allowed: str, hint: str = "") -> ConfigError:
    """ConfigError ``path = value: must be allowed (hint)``; the value's ``repr`` at most 80
    characters: a long one loses its middle (a path keeps its file name, a list its end)."""
    text = repr(value)
    shown = text if len(text) <= 80 else text[:38] + "..." + text[-39:]
    return ConfigError(f"{path} = {shown}: must be {allowed}{hint}")


def _norm(s: str) -> str:
    """Spelling-insensitive form: case, '-' for '_', and the look-alikes o/0, l/1."""
    return s.lower().replace("-", "_").replace("o", "0").replace("l", "1")


def suggest(key: str, allowed) -> str:
    allowed = [str(a) for a in allowed]
    same = [a for a in allowed if _norm(a) == _norm(str(key))]
    near = same or difflib.get_close_matches(str(key), allowed, n=1, cutoff=0.6)
    return f" (did you mean {near[0]!r}?)" if near else ""


def unknown_key(path: str, key: str, allowed, what: str) -> ConfigError:
    allowed = list(allowed)
    listed = ", ".join(allowed) if len(allowed) <= 12 else ", ".join(allowed[:12]) + ", …"
    return ConfigError(f"{path}{'.' if path else ''}{key}: unknown key; must be {what} "
                       f"({listed}){suggest(key, allowed)}")


def _check_keys(table: dict, path: str, allowed, what: str) -> None:
    for k in table:
        if k not in allowed:
            raise unknown_key(path, k, allowed, what)


# ---- value checks ----------------------------------------------------------------------------

def _is_num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _num(path, v, allowed="a number", finite=True, lo=None, lo_open=False):
    if (not _is_num(v) or math.isnan(v) or (finite and not math.isfinite(v))
            or (lo is not None and (v < lo or (lo_open and v == lo)))):
        raise spec_error(path, v, allowed)
    return float(v)


def _int(path, v, allowed="an integer ≥ 1", lo=1, optional=False):
    if optional and v is None:   # (absent)
        return None
    if isinstance(v, bool) or not isinstance(v, int) or v < lo:
        raise spec_error(path, v, allowed)
    return int(v)


def _str(path, v, allowed="a string"):
    if not isinstance(v, str):
        raise spec_error(path, v, allowed)
    return v


def _bool(path, v):
    if not isinstance(v, bool):
        raise spec_error(path, v, "true or false")
    return v


def _choice(path, v, choices):
    if v not in choices:
        hint = suggest(v, choices) if isinstance(v, str) else ""
        raise spec_error(path, v, "one of " + ", ".join(repr(c) for c in choices), hint)
    return v


def check_axis_value(path: str, name: str, v, table: AxisTable = DIPC_TABLE):
    """A single value of axis ``name`` of the right kind (inf allowed for floats)."""
    ax = table.axes[name]
    if ax.kind == "float":
        return _num(path, v, f"a number [{ax.unit}]" if ax.unit else "a number", finite=False)
    if ax.kind == "int":
        if isinstance(v, float) and v.is_integer():
            v = int(v)
        return _int(path, v, "an integer ≥ 0" + (f" [{ax.unit}]" if ax.unit else ""), lo=0)
    if ax.kind == "bool":
        return _bool(path, v)
    if name == "lqr_design" and table.paper_pair:
        return _choice(path, v, ("discrete", "continuous"))
    if name == "profile" and table.paper_pair:
        v = _str(path, v, "a box name or file (dipc.boxes), or '' for none")
        if v:
            from ..boxes import load as load_box

            try:
                load_box(v, path)
            except DipcError as exc:
                raise ConfigError(str(exc)) from None
        return v
    return _str(path, v)


def _axis_name(path: str, key: str, starts: bool, table: AxisTable) -> str:
    """The axis a key of a sweep (or, ``starts``, of [starts]: start_* axes only) names."""
    if key in table.aliases and not starts:
        return table.aliases[key]
    names = [n for n, a in table.axes.items() if not starts or a.group == "start"]
    if key not in names:
        raise unknown_key(path, key, list(_STARTS if starts else _SWEEP) + names,
                          "a start_* axis" if starts else "an axis name or a sweep setting")
    return key


# ---- the spec --------------------------------------------------------------------------------

@dataclass
class AxisSpec:
    """How one axis of a sweep is sampled."""

    name: str
    path: str
    mode: str                   # values | range | relative | offset
    values: list | None = None
    lo: float | None = None
    hi: float | None = None
    steps: int | None = None
    log: bool = False
    kind: str = "float"         # the axis's kind (float, int, bool, str)

    @property
    def gridded(self) -> bool:
        return self.values is not None or self.steps is not None


@dataclass
class SweepSpec:
    name: str
    path: str
    sampling: str
    n: int | None
    seed: int | None
    repeat: int
    use_starts: bool
    axes: list[AxisSpec]
    fixed: dict = field(default_factory=dict)     # raw fixed values (axis -> value or rel table)


@dataclass
class VariantSpec:
    name: str
    path: str
    settings: dict


@dataclass
class RoaSpec:
    samples_on: int
    samples_inside: int
    level_min: float
    level_max: float
    rel_tol: float
    max_steps: int
    done_level: float
    variants: list[VariantSpec]


@dataclass
class StudySpec:
    text: str
    source: str
    data: dict
    hash: str
    name: str
    description: str
    kind: str
    duration: float
    seed: int
    chunk_size: int
    metrics: tuple
    model: str
    noise_profile: tuple
    fixed: dict
    starts: SweepSpec | None = None
    sweeps: list[SweepSpec] = field(default_factory=list)
    summary: dict = field(default_factory=dict)
    roa: RoaSpec | None = None
    #: the axes of the study's (plant, controller) pair (the paper's: the 0.1 axes)
    axes: AxisTable = DIPC_TABLE

    @property
    def paper_pair(self) -> bool:
        return self.axes.paper_pair

    @property
    def short_hash(self) -> str:
        return self.hash[:12]

    @property
    def sampled_axes(self) -> list[AxisSpec]:
        """The axes of every sweep and of [starts]."""
        return [a for s in self.sweeps + ([self.starts] if self.starts else []) for a in s.axes]


def study_hash(data: dict) -> str:
    """sha256 of the study's content (comments and layout of the file do not count)."""
    canon = json.dumps(data, sort_keys=True, default=str, allow_nan=True, separators=(",", ":"))
    return hashlib.sha256(canon.encode()).hexdigest()


def load_study(source) -> StudySpec:
    """Read a study file (a path, or ``builtin:NAME``) and validate it."""
    src = str(source)
    if src.startswith("builtin:") or (src in BUILTIN and not Path(src).exists()):
        name = src.split(":", 1)[-1]
        if name not in BUILTIN:
            raise spec_error("study", src, "a study file or builtin:" + "|builtin:".join(BUILTIN),
                             suggest(name, BUILTIN))
        return parse_study(BUILTIN[name], f"builtin:{name}")
    path = Path(src)
    if not path.is_file():
        raise spec_error("study", src, "an existing study file (.toml) or builtin:NAME "
                         f"({', '.join(BUILTIN)})")
    try:
        text = path.read_text(encoding="utf-8-sig")  # with or without a byte-order mark
    except (OSError, UnicodeDecodeError) as exc:
        raise spec_error("study", src, f"a readable UTF-8 file ({exc})") from None
    return parse_study(text, str(path))


def parse_study(text: str, source: str = "<study>") -> StudySpec:
    """Validate the TOML ``text`` of a study file."""
    data = toml_loads(text, source)
    _check_keys(data, "", _TOP, "a top-level table")
    for key in _TOP:
        if key in data and key != "sweep" and not isinstance(data[key], dict):
            raise spec_error(key, data[key], "a table [" + key + "]")
    st = data.get("study", {})
    _check_keys(st, "study", _STUDY, "a [study] setting")
    name = _str("study.name", st.get("name", Path(source).stem if source else "study"))
    if (not name or any(c in name for c in "/\\\0") or name.startswith(".")
            or len(name) > MAX_NAME or any(ord(c) < 32 for c in name)):
        raise spec_error("study.name", name, f"a non-empty name usable as a folder name (at most "
                         f"{MAX_NAME} characters, no '/', '\\' or control characters, not "
                         "starting with '.')")
    kind = _choice("study.kind", st.get("kind", "roa" if "roa" in data else "sweep"), KINDS)
    duration = _num("study.duration", st.get("duration", 8.0), "a finite number of seconds > 0",
                    lo=0.0, lo_open=True)
    seed = _int("study.seed", st.get("seed", 0), "an integer ≥ 0", lo=0)
    chunk_size = _int("study.chunk_size", st.get("chunk_size", 200),
                      "an integer ≥ 1 (runs per chunk)")
    default_method = _choice("study.sampling", st.get("sampling", "grid"), METHODS)
    table = _table(st)
    metrics = _metrics(st.get("metrics"), table)

    fixed_raw = data.get("fixed", {})
    pl = registered_plant(table.plant)
    presets = tuple(PRESETS) if table.paper_pair else pl.preset_names
    model = fixed_raw.get("model", "paper" if table.paper_pair else default_preset(pl))
    _choice("fixed.model", model, presets)
    profile = fixed_raw.get("noise_profile", list(table.noise_profile))
    width = len(table.state)
    if (not isinstance(profile, list) or len(profile) != width
            or not all(_is_num(v) and math.isfinite(v) and v >= 0 for v in profile)):
        raise spec_error("fixed.noise_profile", profile,
                         f"{width} finite numbers ≥ 0 (σ of {', '.join(table.state)})")
    fixed = _fixed({k: v for k, v in fixed_raw.items() if k not in FIXED_ONLY}, "fixed", table)

    spec = StudySpec(text=text, source=source, data=data, hash=study_hash(data), name=name,
                     description=str(st.get("description", "")), kind=kind, duration=duration,
                     seed=seed, chunk_size=chunk_size, metrics=metrics, model=model,
                     noise_profile=tuple(float(v) for v in profile), fixed=fixed, axes=table)
    if kind == "roa":
        if not table.paper_pair:
            raise spec_error("study.kind", kind, "'sweep' for a study of another plant or "
                             "controller than the paper's (the ROA study measures the DIPC's "
                             "LQR catch)")
        for key in ("starts", "sweep"):
            if key in data:
                raise spec_error(key, "…", "absent in a study of kind 'roa' (it has [roa] only)")
        if "roa" not in data:
            raise spec_error("roa", None, "a [roa] table for a study of kind 'roa'")
        spec.roa = _roa(data["roa"])
    else:
        _sweeps(spec, data, default_method)
    spec.summary = _summary(data.get("summary", {}), spec)
    return spec


def _sweeps(spec: StudySpec, data: dict, default_method: str) -> None:
    """The [starts] and [[sweep]] tables of a sweep study into ``spec``."""
    if "roa" in data:
        raise spec_error("study.kind", spec.kind, "'roa' when the file has a [roa] table")
    if "starts" in data:
        spec.starts = _sweep(data["starts"], "starts", default_method, starts=True,
                             axes_table=spec.axes)
    sweeps = data.get("sweep")
    if sweeps is None:
        raise ConfigError("sweep: missing; a study needs at least one [[sweep]] table with its axes")
    if not isinstance(sweeps, list) or not all(isinstance(s, dict) for s in sweeps) or not sweeps:
        raise spec_error("sweep", sweeps, "an array of tables [[sweep]]")
    for i, sw in enumerate(sweeps):
        s = _sweep(sw, f"sweep[{i}]", default_method, axes_table=spec.axes)
        if s.name in {x.name for x in spec.sweeps}:
            raise spec_error(f"sweep[{i}].name", s.name, "unique among the sweeps")
        spec.sweeps.append(s)


def _table(st: dict) -> AxisTable:
    """The axis table of the study's [study] plant and controller (the paper's pair by default)."""
    plant = _str("study.plant", st.get("plant", "dipc"), "a plant name (dipc.plants())")
    ctrl = st.get("controller")
    if ctrl is not None and not isinstance(ctrl, str):
        raise spec_error("study.controller", ctrl, "a controller name (dipc.controllers())")
    try:
        return table_for(plant, ctrl)
    except DipcError as exc:
        msg = str(exc)
        key = "study.plant" if msg.startswith("plant") else "study.controller"
        raise ConfigError(f"{key}{msg[msg.index(' '):]}" if " = " in msg else f"{key}: {msg}") from None


#: what every run of any plant reports (final_state expands to final_<state entry>)
PLANT_METRICS = ("success", "t_catch", "t_end", "stop_reason", "energy_spent", "final_state")


def _metrics(value, table: AxisTable = DIPC_TABLE) -> tuple:
    """study.metrics (None: the pair's default) as metric names, each group expanded, success
    first. Another pair than the paper's keeps PLANT_METRICS, the peak of each input and state
    entry and the metrics its compiled controller reports (its default settings)."""
    if table.paper_pair:
        every, groups, default = BATCH_METRICS, METRIC_GROUPS, DEFAULT_METRICS
    else:
        peaks = tuple(f"max_abs_{u}" for u in table.inputs)
        c = build_controller(registered_plant(table.plant), table.controller)
        k = c.compiled() if callable(getattr(c, "compiled", None)) else None
        every = (PLANT_METRICS + peaks + tuple(f"max_abs_{s}" for s in table.state)
                 + (tuple(k.metrics) if k is not None else ()))
        groups = {"peaks": peaks, "energy": ("energy_spent",), "times": ("t_catch",), "all": every}
        default = ("success", "t_catch") + peaks + ("stop_reason",)
    value = list(default) if value is None else value
    allowed = every + tuple(groups)
    if not isinstance(value, list) or not value:
        raise spec_error("study.metrics", value, "a non-empty list of metric names")
    for i, m in enumerate(value):
        if m not in allowed:
            raise spec_error(f"study.metrics[{i}]", m, "one of " + ", ".join(allowed),
                             suggest(m, allowed))
    return tuple(dict.fromkeys(["success", *(n for m in value for n in groups.get(m, (m,)))]))


def _fixed(table: dict, path: str, axes: AxisTable = DIPC_TABLE) -> dict:
    """Fixed values: axis -> number/bool/str, or {'relative': r} / {'offset': o}; vectors expanded."""
    if not isinstance(table, dict):
        raise spec_error(path, table, "a table of axis = value")
    out: dict = {}
    vectors, known = axes.vectors, axes.axes
    for k, v in table.items():
        p = f"{path}.{k}"
        k = axes.aliases.get(k, k)
        if k in vectors:
            comps = vectors[k]
            if not isinstance(v, list) or len(v) != len(comps):
                raise spec_error(p, v, f"a list of {len(comps)} numbers ({', '.join(comps)})")
            for j, (c, x) in enumerate(zip(comps, v, strict=True)):
                out[c] = check_axis_value(f"{p}[{j}]", c, x, axes)
            continue
        if k in FIXED_ONLY:
            raise spec_error(p, v, "set in the global [fixed] table only")
        if k not in known:
            raise unknown_key(path, k, list(vectors) + list(FIXED_ONLY) + list(known),
                              f"an axis name or a vector ({', '.join(vectors)})")
        if isinstance(v, dict):
            _check_keys(v, p, ("relative", "offset"), "relative or offset")
            if len(v) != 1:
                raise spec_error(p, v, "a number, or {relative = r} or {offset = o}")
            (mode, x), = v.items()
            if known[k].kind != "float":
                raise spec_error(p, v, f"a plain value (axis {k} is {known[k].kind})")
            out[k] = {mode: _num(f"{p}.{mode}", x)}
        else:
            out[k] = check_axis_value(p, k, v, axes)
    return out


def _axis(path: str, name: str, v, table: AxisTable = DIPC_TABLE) -> AxisSpec:
    ax = table.axes[name]
    if isinstance(v, list):
        v = {"values": v}
    if not isinstance(v, dict):
        raise spec_error(path, v, "a list of values, or a table {values = […]}, "
                         "{range = [lo, hi], steps = N}, {relative = [lo, hi]} or {offset = [lo, hi]}"
                         " (a single value goes in fixed)")
    _check_keys(v, path, _AXIS, "an axis setting")
    modes = [m for m in ("values", "range", "relative", "offset") if m in v]
    if len(modes) != 1:
        raise spec_error(path, v, "exactly one of values, range, relative, offset")
    mode = modes[0]
    log = _bool(path + ".log", v.get("log", False))
    steps = _int(path + ".steps", v.get("steps"), "an integer ≥ 1 (grid points)", optional=True)
    if mode == "values":
        vals = v["values"]
        if not isinstance(vals, list) or not vals:
            raise spec_error(path + ".values", vals, "a non-empty list")
        vals = [check_axis_value(f"{path}.values[{i}]", name, x, table) for i, x in enumerate(vals)]
        for key, given in (("steps", steps), ("log", log)):   # (steps is None or ≥ 1)
            if given:
                raise spec_error(f"{path}.{key}", given, "absent when values are listed")
        return AxisSpec(name, path, mode, values=vals, kind=ax.kind)
    if ax.kind not in ("float", "int"):
        raise spec_error(f"{path}.{mode}", v[mode], f"absent: axis {name} is {ax.kind}; list its values")
    if mode in ("relative", "offset") and ax.kind != "float":
        raise spec_error(f"{path}.{mode}", v[mode], "range or values for an integer axis")
    w = v[mode]
    if (not isinstance(w, list) or len(w) != 2
            or not all(_is_num(x) and math.isfinite(x) for x in w) or not w[0] <= w[1]):
        raise spec_error(f"{path}.{mode}", w, "[lo, hi]: two finite numbers with lo ≤ hi")
    lo, hi = float(w[0]), float(w[1])
    if mode == "relative" and lo <= -1.0:
        raise spec_error(f"{path}.relative", v[mode], "fractions > −1 (−0.5 is −50 %)")
    if log and mode == "range" and lo <= 0:
        raise spec_error(path + ".log", log, "false for a range that is not > 0")
    if log and mode != "range":
        raise spec_error(path + ".log", log, "used with range only")
    return AxisSpec(name, path, mode, lo=lo, hi=hi, steps=steps, log=log, kind=ax.kind)


def _sweep(table, path: str, default_method: str, starts: bool = False,
           axes_table: AxisTable = DIPC_TABLE) -> SweepSpec:
    """[starts] or a [[sweep]] table (a table: parse_study and _sweeps checked that)."""
    reserved = _STARTS if starts else _SWEEP
    name = path if starts else _str(path + ".name", table.get("name", path.replace("[", "").replace("]", "")))
    if not name:
        raise spec_error(path + ".name", name, "a non-empty string")
    method = _choice(path + ".sampling", table.get("sampling", default_method), METHODS)
    n = _int(path + ".n", table.get("n"), "an integer ≥ 1 (samples)", optional=True)
    seed = _int(path + ".seed", table.get("seed"), "an integer ≥ 0", lo=0, optional=True)
    repeat = 1 if starts else _int(path + ".repeat", table.get("repeat", 1), "an integer ≥ 1")
    use_starts = True if starts else _bool(path + ".starts", table.get("starts", True))
    fixed = {} if starts else _fixed(table.get("fixed", {}), path + ".fixed", axes_table)
    axes = [_axis(f"{path}.{k}", _axis_name(path, k, starts, axes_table), v, axes_table)
            for k, v in table.items() if k not in reserved]
    clash = sorted(set(fixed) & {a.name for a in axes})
    if clash:
        raise spec_error(f"{path}.fixed.{clash[0]}", fixed[clash[0]], f"absent: {clash[0]} is an axis of this sweep")
    sampled = [a for a in axes if not a.gridded]
    if method == "grid" and sampled:
        a = sampled[0]
        raise spec_error(a.path, {a.mode: [a.lo, a.hi]},
                         "given steps (or values) in a grid sweep; or set sampling = 'random' or 'lhs'")
    if method != "grid":
        if not sampled:
            raise spec_error(path + ".sampling", method,
                             "'grid' when every axis has steps or values (a random or lhs "
                             "sweep samples the axes that have a range and no steps)")
        if n is None:
            raise spec_error(path + ".n", None, f"the number of samples of a {method} sweep")
    elif n is not None:
        raise spec_error(path + ".n", n, "absent in a grid sweep (the grid sets the count)")
    if starts and not axes:
        raise spec_error(path, table, "at least one start_* axis")
    return SweepSpec(name=name, path=path, sampling=method, n=n, seed=seed, repeat=repeat,
                     use_starts=use_starts, axes=axes, fixed=fixed)


def _summary(table, spec: StudySpec) -> dict:
    _check_keys(table, "summary", _SUMMARY, "a [summary] setting")
    out: dict = {"title": str(table.get("title", spec.name))}
    axis_names = {a.name for a in spec.sampled_axes}
    def known(path, v):
        if v not in axis_names:
            raise spec_error(path, v, "an axis varied by the study (" + ", ".join(sorted(axis_names)) + ")",
                             suggest(v, axis_names))
        return v
    hm = table.get("heatmaps", [])
    if not isinstance(hm, list) or not all(isinstance(p, list) and len(p) == 2 for p in hm):
        raise spec_error("summary.heatmaps", hm, "a list of [axis, axis] pairs")
    out["heatmaps"] = [[known(f"summary.heatmaps[{i}][{j}]", a) for j, a in enumerate(p)]
                       for i, p in enumerate(hm)]
    gb = table.get("group_by", [])
    if not isinstance(gb, list):
        raise spec_error("summary.group_by", gb, "a list of axis names")
    out["group_by"] = [known(f"summary.group_by[{i}]", a) for i, a in enumerate(gb)]
    out["maximize"] = mx = table.get("maximize")
    if mx is not None:
        known("summary.maximize", mx)
        if mx not in out["group_by"]:
            raise spec_error("summary.maximize", mx, "one of summary.group_by")
    out["threshold"] = _num("summary.threshold", table.get("threshold", 1.0),
                            "a success rate in [0, 1]", lo=0.0)
    if out["threshold"] > 1:
        raise spec_error("summary.threshold", out["threshold"], "a success rate in [0, 1]")
    out["scores"] = _bool("summary.scores", table.get("scores", False))
    return out


def _roa(table) -> RoaSpec:
    _check_keys(table, "roa", _ROA, "a [roa] setting")
    on = _int("roa.samples_on", table.get("samples_on", 200), "an integer ≥ 0", lo=0)
    ins = _int("roa.samples_inside", table.get("samples_inside", 100), "an integer ≥ 0", lo=0)
    if on + ins == 0:
        raise spec_error("roa.samples_on", on, "> 0 (or samples_inside > 0)")
    lmin = _num("roa.level_min", table.get("level_min", 0.01), "a number > 0", lo=0, lo_open=True)
    lmax = _num("roa.level_max", table.get("level_max", 100.0), f"a finite number > level_min = {lmin}")
    if lmax <= lmin:
        raise spec_error("roa.level_max", lmax, f"> level_min = {lmin}")
    tol = _num("roa.rel_tol", table.get("rel_tol", 0.02), "a number > 0 (hi/lo − 1 at which bisection stops)",
               lo=0, lo_open=True)
    steps = _int("roa.max_steps", table.get("max_steps", 30), "an integer ≥ 1")
    done = _num("roa.done_level", table.get("done_level", 1e-8),
                "a number > 0 (V below which a run counts as converged)", lo=0, lo_open=True)
    var = table.get("variant")
    if not isinstance(var, list) or not var or not all(isinstance(v, dict) for v in var):
        raise spec_error("roa.variant", var, "an array of tables [[roa.variant]] (at least one)")
    variants: list[VariantSpec] = []
    for i, v in enumerate(var):
        p = f"roa.variant[{i}]"
        _check_keys(v, p, _VARIANT, "a variant setting")
        name = _str(p + ".name", v.get("name", f"variant{i}"))
        if name in {x.name for x in variants}:
            raise spec_error(p + ".name", name, "unique among the variants")
        s = {"lqr_design": _choice(p + ".lqr_design", v.get("lqr_design", "discrete"),
                                   ("discrete", "continuous")),
             "control_rate": _num(p + ".control_rate", v.get("control_rate", 1000.0),
                                  "a finite number of Hz > 0", lo=0, lo_open=True),
             "substeps": (_int(p + ".substeps", v["substeps"]) if "substeps" in v else None),
             "model": _choice(p + ".model", v.get("model", "paper"), tuple(PRESETS))}
        for k in ("u1_max", "u2_max", "rail", "stay_below"):
            s[k] = _num(f"{p}.{k}", v.get(k, math.inf), "a number > 0 (inf for none)",
                        finite=False, lo=0, lo_open=True)
        for k, width in (("lqr_q", 6), ("lqr_r", 2)):
            if k in v:
                w = v[k]
                if not isinstance(w, list) or len(w) != width or not all(_is_num(x) for x in w):
                    raise spec_error(f"{p}.{k}", w, f"{width} numbers")
                s[k] = tuple(float(x) for x in w)
        for f in PARAM_FIELDS:
            if f"plant_{f}" in v:
                s[f"plant_{f}"] = _num(f"{p}.plant_{f}", v[f"plant_{f}"], "a finite number")
        variants.append(VariantSpec(name, p, s))
    return RoaSpec(on, ins, lmin, lmax, tol, steps, done, variants)
