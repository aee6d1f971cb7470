"""Boxes: named sets of limits, as scenario fragments (TOML), for single runs and the benchmark.

A box file holds the ``[sim]`` keys of a scenario (``u1_max``, ``u2_max``, ``rail``,
``th1_limits``, ``control_rate``, …; see :mod:`dipc.scenario`), and may hold ``description``,
``duration`` and ``initial_state``. ``dipc simulate --box NAME|FILE`` applies one to a run as
scenario overrides, before the command's other options (which may change any key again). An
optional ``[benchmark]`` table is read by ``dipc benchmark`` only: the box's start set
(``starts``: named starts of :data:`NAMED_STARTS`; ``random_th1``,
``random_th2``: the ranges [rad] of link 1 and link 2 of the seeded random starts).

A box may hold a ``[rig]`` table (:mod:`dipc.rig`: a DIPC or plant that behaves like hardware;
``--profile`` applies it), and the ``[settings]`` of its ``controller``. A box of another plant
names it (``plant``; its [sim] keys and start are that plant's) and may name the ``rules`` it is
scored by (``dfki``: :mod:`dipc.dfki`). The shipped boxes are this folder's ``*.toml``
(:func:`names`; each file's ``description`` says what it bounds, its ``[benchmark]`` table
which starts it takes: ``restricted`` only starts with link 1 near upright); any other TOML
file of this form is a box too: give its path.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass, field
from pathlib import Path

from .._util.values import _err, _number, _numbers, _show, check_keys, toml_loads
from ..core.registry import check_pair, controller_settings, plants
from ..core.registry import plant as registered_plant
from ..core.settings import build
from ..errors import ConfigError, DipcError
from ..params import PAPER_START
from ..scenario import _SECTIONS, SIM_KEYS, _controller, _initial_state, _sim
from ..sim import plant_scenario
from ..sim.rig import from_table

HERE = Path(__file__).parent
TOP_KEYS = ("description", "duration", "initial_state", "sim", "rig", "benchmark", "plant",
            "controller", "rules", "settings")
#: the rule sets a box may name (``rules``): their success test, criteria and score
RULES = ("dfki",)
BENCHMARK_KEYS = ("starts", "random_th1", "random_th2", "success")
#: the success tests a box's runs may be scored by (``[benchmark] success``; dipc.criteria):
#: settled in the plant's success region, or held by the catch controller to the end
SUCCESS_TESTS = ("settled", "held")
#: the default ranges of the random starts' link angles [rad] (a box's [benchmark] may narrow
#: them): a full turn about the upright, so that θ1 − π/2 of a start is its distance from upright
FULL_TURN_TH1 = (0.5 * math.pi - math.pi, 0.5 * math.pi + math.pi)
FULL_TURN_TH2 = (-math.pi, math.pi)
#: the named starts a box's start set may list (x, ẋ, θ1, θ̇1, θ2, θ̇2): the paper's (34) and
#: both links hanging at rest
NAMED_STARTS = {"paper": tuple(float(v) for v in PAPER_START),
                "hanging": (0.0, 0.0, -0.5 * math.pi, 0.0, 0.0, 0.0)}
#: the named starts of a box that lists none
DEFAULT_STARTS = ("paper", "hanging")


def names(plant: str | None = None) -> tuple[str, ...]:
    """The shipped boxes, by name (``plant``: only the boxes of that plant; a box without a
    ``plant`` key is a DIPC box)."""
    every = tuple(sorted(p.stem for p in HERE.glob("*.toml")))
    if plant is None:
        return every
    return tuple(n for n in every if (load(n).plant or "dipc") == plant)


@dataclass(frozen=True)
class Box:
    """One box: ``name``, ``source`` (its file), ``description``, ``sim`` (the ``[sim]`` keys as
    written, validated), ``duration`` and ``initial_state`` (None: not set by the box), and its
    benchmark start set: ``starts`` (named starts) and the random starts' ranges ``random_th1``,
    ``random_th2`` [rad]."""

    name: str
    source: str
    description: str = ""
    sim: dict = field(default_factory=dict)
    #: the real rig (its [rig] table, dipc.rig.Rig's fields)
    rig: dict = field(default_factory=dict)
    duration: float | None = None
    initial_state: tuple | None = None
    starts: tuple = DEFAULT_STARTS
    random_th1: tuple = FULL_TURN_TH1
    random_th2: tuple = FULL_TURN_TH2
    #: how the benchmark judges a run in this box (one of :data:`SUCCESS_TESTS`)
    success: str = "settled"
    #: a box of another plant than the DIPC names it; its [sim] keys and start are that plant's
    plant: str | None = None
    #: the controller a run in this box takes when none is chosen; the rules it is scored by
    controller: str | None = None
    rules: str | None = None
    #: the settings of ``controller`` in this box (its [settings] table), applied only to a run
    #: of that controller
    settings: dict = field(default_factory=dict)

    def overrides(self) -> dict:
        """The box as dotted scenario keys (``{"sim.u1_max": 22.3, …}``) for
        :meth:`dipc.Scenario.with_overrides`."""
        over = {f"{t}.{k}": v for t in ("sim", "rig") for k, v in getattr(self, t).items()}
        if self.duration is not None:
            over["duration"] = self.duration
        if self.initial_state is not None:
            over["initial_state"] = list(self.initial_state)
        return over

    def overrides_for(self, scenario) -> dict:
        """:meth:`overrides` in the keys of ``scenario``: the paper's :class:`~dipc.Scenario`
        takes them as written; a :class:`~dipc.plant_scenario.PlantScenario` of the DIPC names
        the joint-1 limits ``joint1_limits``. A box is a DIPC box: another plant is refused."""
        over = self.overrides()
        plant = getattr(scenario, "plant_object", None)
        have = "dipc" if plant is None else plant.name
        if self.plant is not None and have != self.plant:
            raise ConfigError(f"box = {self.name!r}: must be used on the {self.plant} (its "
                              f"limits and start are the {self.plant}'s), not on the {have}")
        # the paper's scenario (a DIPC box on it): its controller is the paper's
        paper = plant is None and self.plant is None
        if (("albahkali" if paper else getattr(scenario, "controller", None))
                == self.controller):
            over.update({f"controller.{k}": v for k, v in self.settings.items()})
        if self.plant is not None or plant is None:
            return over
        if plant.name != "dipc":
            raise ConfigError(f"box = {self.name!r}: must be used on the dipc (its limits are "
                              f"the DIPC's: u1, u2, rail, th1), not on the {plant.name}")
        return {("sim.joint1_limits" if k == "sim.th1_limits" else k): v for k, v in over.items()}

    def sim_config(self):
        """The box's limits (and rig) as a :class:`dipc.SimConfig` (the other settings at
        their defaults); a box of another plant: its :class:`dipc.runs.RunSettings`."""
        if self.plant is not None:
            return plant_scenario._sim(dict(self.sim), registered_plant(self.plant))
        s = _sim(dict(self.sim))
        return dataclasses.replace(s, rig=from_table(dict(self.rig))) if self.rig else s

    def batch_overrides(self, controller: str | None = None) -> dict:
        """The box as keyword arguments of :func:`dipc.simulate_many` (the paper's pair): its
        ``[sim]`` limits, its rig as a :class:`dipc.rig.Rig`, and its ``[settings]`` when the
        box's controller is the paper's (``controller = "albahkali"``). A box of another plant:
        the keywords of :func:`dipc.runs.simulate_many_plant`, its ``[settings]`` when
        ``controller`` is the box's."""
        s = self.sim_config()
        if self.plant is not None:
            # the RunSettings fields its [sim] and [rig] set (the [sim] keys are the plant's
            # names, u1_max …: the settings hold them as u_max), its [settings] for its controller
            default = type(s)()
            out = {f.name: getattr(s, f.name) for f in dataclasses.fields(s)
                   if getattr(s, f.name) != getattr(default, f.name)}
            if self.settings and controller == self.controller:
                out.update(dict(self.settings))
            return out
        out = {k: getattr(s, k) for k in self.sim}
        if self.rig:
            out["rig"] = s.rig
        if self.settings and self.controller == "albahkali":
            cfg = _controller(dict(self.settings))
            out.update({k: getattr(cfg, k) for k in self.settings})
        return out

    def limits(self) -> dict:
        """The limits that matter to a benchmark row: u1_max, u2_max, rail, th1_limits."""
        s = self.sim_config()
        return {"u1_max": s.u1_max, "u2_max": s.u2_max, "rail": s.rail,
                "th1_limits": tuple(s.th1_limits)}

    def inside(self, state) -> bool:
        """Whether a DIPC start lies within the box's rail and link 1's range."""
        lim = self.limits()
        lo, hi = lim["th1_limits"]
        return abs(state[0]) <= lim["rail"] and lo <= state[2] <= hi

    def text(self) -> str:
        """One line saying what the box bounds."""
        if self.plant is not None:
            rs, pl = self.sim_config(), registered_plant(self.plant)
            lims = [f"|{n}| ≤ {v:g} {unit}" for n, unit, v in
                    zip(pl.inputs.names, pl.inputs.units, rs.u_max_array(pl), strict=True) if math.isfinite(v)]
            return ", ".join([f"the {self.plant}", f"{rs.control_rate:g} Hz"] + lims)
        lim = self.limits()
        parts = [f"|{name}| ≤ {lim[key]:g} {unit}" for key, name, unit in
                 (("u1_max", "u1", "N"), ("u2_max", "u2", "N·m"), ("rail", "x", "m"))
                 if math.isfinite(lim[key])]
        lo, hi = lim["th1_limits"]
        if math.isfinite(lo) or math.isfinite(hi):
            parts.append(f"θ1 ∈ [{lo:.4g}, {hi:.4g}] rad")
        if self.rig:
            parts.append("rig: " + self.sim_config().rig.text())
        return ", ".join(parts) or "no limits"


def load(arg, field_name: str = "box") -> Box:
    """A box by name (one of :func:`names`) or by the path of a TOML file; every key checked."""
    if isinstance(arg, Box):
        return arg
    text = str(arg)
    path = Path(text)
    if text.endswith(".toml") or path.is_file() or "/" in text:
        if not path.is_file():
            what = "a folder" if path.is_dir() else "no such file"
            raise ConfigError(f"{field_name} = {text!r}: must be a box name ({', '.join(names())}) "
                              f"or an existing TOML file ({what})")
        return _read(path, path.stem, str(path), field_name)
    if text not in names():
        near = difflib.get_close_matches(text, names(), 1)
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        raise ConfigError(f"{field_name} = {text!r}: must be one of {', '.join(names())} or the "
                          f"path of a box TOML file{hint}")
    return _read(HERE / f"{text}.toml", text, text, field_name)


def _read(path: Path, name: str, source: str, field_name: str) -> Box:
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError:
        raise ConfigError(f"{field_name} = {source!r}: not a UTF-8 text file") from None
    data = toml_loads(text, f"{field_name} = {source!r}")
    if not data:
        raise ConfigError(f"{field_name} = {source!r}: must set at least one limit ([sim] u1_max, "
                          "u2_max, rail, ...; see docs/comparison.md); this file sets nothing")
    try:
        return from_dict(data, name, source)
    except ConfigError as exc:
        raise ConfigError(f"{source}: {exc}") from None


def from_dict(data: dict, name: str, source: str = "") -> Box:
    """A box from the file layout (see the module doc). A box of another plant: ``plant``, its
    [sim] keys and start; ``controller`` and ``rules`` optional; no [benchmark] (dipc benchmark
    --plant NAME runs it from its one start, scored by its rules)."""
    check_keys("", data, TOP_KEYS, _SECTIONS)
    plant = data.get("plant")
    if plant is None and "rules" in data:
        raise _err("rules", data["rules"], "absent in a DIPC box (a box of another plant, with "
                                           "plant = NAME, may name its rules)")
    if plant is not None and plant not in plants():
        raise _err("plant", plant, "one of " + ", ".join(plants()))
    if plant is not None and "benchmark" in data:
        raise _err("benchmark", data["benchmark"], f"absent in a box of the {plant} (dipc "
                                                   "benchmark runs it from its one start)")
    kw = {"plant": plant, **_controller_keys(data, plant or "dipc")}
    if "rules" in data:
        if data["rules"] not in RULES:
            raise _err("rules", data["rules"], "one of " + ", ".join(RULES))
        kw["rules"] = data["rules"]
    kw.update(_run_keys(data, None if plant is None else registered_plant(plant)))
    if plant is None:
        kw.update(_benchmark(data.get("benchmark", {}), _SECTIONS))
    return Box(name=name, source=source or name, **kw)


def _controller_keys(data: dict, plant: str) -> dict:
    """A box file's ``controller`` (one that serves ``plant``) and its ``settings``, checked as
    the controller's settings are (the paper's: as a scenario's [controller] is), as Box fields."""
    kw: dict = {}
    if "controller" in data:
        check_pair(plant, data["controller"])
        kw["controller"] = data["controller"]
    if "settings" not in data:
        return kw
    if "controller" not in kw or not isinstance(data["settings"], dict):
        raise _err("settings", data["settings"], "a table of the box's controller's settings "
                                                 "(with controller = NAME)")
    if kw["controller"] == "albahkali":
        try:
            _controller(dict(data["settings"]))
        except DipcError as exc:
            raise ConfigError(str(exc).replace("controller.", "settings.", 1)) from None
    elif (cls := controller_settings(kw["controller"])) is not None:
        build(cls, dict(data["settings"]), registered_plant(plant), path="settings")
    kw["settings"] = dict(data["settings"])
    return kw


def _run_keys(data: dict, pl) -> dict:
    """A box file's ``description``, ``[sim]``, ``[rig]``, ``duration`` and ``initial_state``,
    as Box fields, each checked as a scenario's of the box's plant ``pl`` is (None: the DIPC's,
    as the paper's scenario checks them), the rig as a :class:`dipc.rig.Rig` for that plant."""
    kw: dict = {}
    if "description" in data:
        if not isinstance(data["description"], str):
            raise _err("description", data["description"], "a string")
        kw["description"] = data["description"]
    sim = data.get("sim", {})
    try:
        if pl is None:
            check_keys("sim", sim, SIM_KEYS, _SECTIONS)
            _sim(dict(sim))
        elif not isinstance(sim, dict):
            raise _err("sim", sim, "a table")
        else:
            plant_scenario._sim(dict(sim), pl)
    except DipcError as exc:
        raise ConfigError(str(exc)) from None
    kw["sim"] = dict(sim)
    if "rig" in data:
        rig = from_table(data["rig"])   # every key and value checked
        if pl is not None:
            rig.check_for(pl)
        kw["rig"] = dict(data["rig"])
    if "duration" in data:
        d = _number("duration", data["duration"])
        if not (math.isfinite(d) and d > 0):
            raise _err("duration", data["duration"], "a finite number of seconds > 0")
        kw["duration"] = d
    if "initial_state" in data:
        v = data["initial_state"]
        kw["initial_state"] = (_initial_state(v) if pl is None
                               else plant_scenario._initial_state(v, pl))
    return kw


def _benchmark(bench: dict, sections) -> dict:
    """A DIPC box's [benchmark] table, checked, as Box fields."""
    check_keys("benchmark", bench, BENCHMARK_KEYS, sections)
    kw: dict = {}
    if "starts" in bench:
        v = bench["starts"]
        if not isinstance(v, list) or not all(isinstance(s, str) for s in v):
            raise _err("benchmark.starts", v, "a list of start names (" + ", ".join(NAMED_STARTS)
                       + ")")
        for s in v:
            if s not in NAMED_STARTS:
                raise ConfigError(f"benchmark.starts = {_show(v)}: {s!r} must be one of "
                                  + ", ".join(NAMED_STARTS))
        kw["starts"] = tuple(v)
    if "success" in bench:
        if bench["success"] not in SUCCESS_TESTS:
            raise _err("benchmark.success", bench["success"], "one of " + ", ".join(SUCCESS_TESTS))
        kw["success"] = bench["success"]
    for k in ("random_th1", "random_th2"):
        if k in bench:
            lo, hi = _numbers(f"benchmark.{k}", bench[k], 2, expr=True)
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise _err(f"benchmark.{k}", bench[k], "two finite angles lo < hi [rad]")
            kw[k] = (lo, hi)
    return kw


__all__ = ["Box", "load", "names", "from_dict", "NAMED_STARTS"]
