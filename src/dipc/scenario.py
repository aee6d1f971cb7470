"""Scenario files: one run's parameters, controller, simulator settings and start state in TOML.

A scenario file has up to five tables and three top-level keys, every one optional (a missing
one takes the paper's value)::

    description = "the paper's Sec. VI run"        # free text
    duration = 8.0                                  # s
    seed = 0                                        # seeds the sensor noise
    initial_state = [0.0, 0.0, 1.45, 0.0, "-2*pi/3", 0.0]   # or an [initial_state] table

    [params]           # preset = "paper" and overrides of m0 m1 m2 l1 l2 d1 d2 I1 I2 g b0
    [plant]            # the simulated plant: [params] with these changed, e.g. m2 = 0.12
    [controller]       # any field of dipc.SwingUpConfig: k1 k2 k3 alpha … lqr_q lqr_r lqr_design
    [sim]              # control_rate substeps u1_max u2_max rail th1_limits noise_std delay
    [rig]              # the real rig (dipc.rig.Rig): encoder_counts compute_delay actuator_lag
                       # coulomb viscous model_error estimator predict …

``[params]`` is the model the controller is designed with and believes; ``[plant]`` (optional)
changes the simulated plant only, for a model-mismatch run. ``[plant] kind`` (default
``"dipc"``) and ``[controller] kind`` (default ``"albahkali"``, the paper's) choose the plant
and the controller by registry name: any other pair is a
:class:`dipc.plant_scenario.PlantScenario`, whose keys are that plant's and controller's.

Angles may be written as expressions of numbers and ``pi`` (``"pi/2"``, ``"-2*pi/3"``); TOML's
``inf`` means "no limit". Every problem (unknown or misspelt key, wrong type, value out of range,
control rate too slow for the brake gain) raises :class:`dipc.ConfigError` naming the key's
path, e.g. ``controller.k3 = -5.0: must be a finite number > 0``.

:meth:`Scenario.to_toml` writes the complete scenario back; it loads to an equal scenario.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._values import (
    _err,
    _number,
    check_keys,
    parse_number,
    state_of,
    state_of_text,
    toml_loads,
    unknown_key,
)
from .control import SwingUpConfig, SwingUpController, check_control_rate
from .core.registry import plant as registered_plant
from .core.settings import build, values_of
from .errors import ConfigError, prefixed
from .model import STATE_NAMES
from .params import PAPER, PAPER_START, PARAM_FIELDS, PRESETS, Params
from .rig import Rig
from .rig import from_table as _rig
from .sim import SimConfig, matched_limits, plant_scenario, simulate
from .sim.plant_scenario import (
    RIG_NOTE,
    TOP_KEYS,
    PlantScenario,
    ScenarioFile,
    read_sim,
    read_top,
    with_source,
)
from .trajectory import Trajectory

SIM_KEYS = tuple(f.name for f in dataclasses.fields(SimConfig) if f.name != "rig")
CONTROLLER_KEYS = tuple(f.name for f in dataclasses.fields(SwingUpConfig))
PARAMS_KEYS = ("preset",) + PARAM_FIELDS
#: ``kind`` is reserved for the plant type (only "dipc" so far)
PLANT_KEYS = ("kind",) + PARAM_FIELDS
PLANT_KINDS = ("dipc",)   # this module's; any other plant is a plant_scenario.PlantScenario
RIG_KEYS = Rig.keys()
_SECTIONS = {"params": PARAMS_KEYS, "plant": PLANT_KEYS, "controller": CONTROLLER_KEYS,
             "sim": SIM_KEYS, "rig": RIG_KEYS, "initial_state": STATE_NAMES}


# --------------------------------------------------------------------------- errors and values

def _unknown(path: str, key: str, value, allowed: tuple) -> ConfigError:
    """An unknown key, with the closest allowed key (or the section it belongs to) suggested."""
    return unknown_key(path, key, value, allowed, _SECTIONS)


def _finite_state(path: str, s) -> tuple:
    for name, v in zip(STATE_NAMES, s, strict=True):
        if not math.isfinite(v):
            raise _err(f"{path}.{name}", v, "finite")
    return tuple(float(v) for v in s)


# --------------------------------------------------------------------------- the scenario

@dataclass(frozen=True)
class Scenario(ScenarioFile):
    """Everything one run needs; :meth:`run` makes the :class:`~dipc.Trajectory`.

    ``params`` the controller's model (and the plant), ``config`` the swing-up settings,
    ``sim`` the simulator settings, ``initial_state`` (x, ẋ, θ1, θ̇1, θ2, θ̇2), ``duration`` [s],
    ``seed`` for the sensor noise. ``plant`` changes the simulated plant only: a mapping of
    parameter names to values (or a :class:`~dipc.Params`, kept as its differences from
    ``params``); :attr:`plant_params` is the plant simulated. Validated on creation (including
    that the control rate is fast enough for the brake gain k3, that the run lasts at least one
    control period and that it fits :data:`dipc.sim.LIMITS`) by the generic scenario it stands
    for, ``PlantScenario("dipc", "albahkali")`` (:meth:`generic`). Use :meth:`replace` for
    variants.
    """

    params: Params = PAPER
    config: SwingUpConfig = field(default_factory=SwingUpConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    initial_state: tuple = PAPER_START
    duration: float = 8.0
    seed: int = 0
    description: str = ""
    plant: tuple = ()

    def __post_init__(self) -> None:
        for name, cls in (("params", Params), ("config", SwingUpConfig), ("sim", SimConfig)):
            if not isinstance(getattr(self, name), cls):
                raise _err(name, type(getattr(self, name)).__name__, f"a dipc.{cls.__name__}")
        s = np.asarray(self.initial_state, dtype=object).ravel()
        if s.shape != (6,):
            raise _err("initial_state", self.initial_state, "6 numbers (x, ẋ, θ1, θ̇1, θ2, θ̇2)")
        vals = tuple(_number(f"initial_state.{n}", v, expr=True) for n, v in zip(STATE_NAMES, s, strict=True))
        object.__setattr__(self, "initial_state", _finite_state("initial_state", vals))
        plant = _plant_changes(self.plant, self.params)
        # every other check: this run as PlantScenario("dipc", "albahkali"), whose messages
        # name this face's keys (``sim.th1_limits`` for the generic ``sim.joint1_limits``)
        with prefixed("sim."):
            check_control_rate(self.config, self.sim.control_rate, self.sim.delay)
        matched = matched_limits(self.config, self.sim)   # as swingup_controller matches them
        try:
            generic = PlantScenario(
                plant="dipc", controller="albahkali", preset=_preset_name(self.params),
                params=tuple(self.params.as_dict().items()), plant_changes=plant,
                settings=tuple(values_of(matched).items()), sim=self.sim.run_settings(),
                initial_state=self.initial_state, duration=self.duration, seed=self.seed,
                description=self.description)
        except ConfigError as exc:
            raise ConfigError(str(exc).replace("sim.joint1_limits", "sim.th1_limits")) from None
        for name, v in (("duration", generic.duration), ("seed", generic.seed),
                        ("plant", generic.plant_changes), ("_generic", generic)):
            object.__setattr__(self, name, v)   # as the generic scenario checked them

    def generic(self) -> PlantScenario:
        """This scenario as the generic one of its pair: the same run, the same trajectory."""
        return self._generic

    @property
    def plant_params(self) -> Params:
        """The simulated plant: :attr:`params` with the changes of :attr:`plant`."""
        return self.params.replace(**dict(self.plant)) if self.plant else self.params

    # -- building and running
    def controller(self) -> SwingUpController:
        """The swing-up controller this scenario describes, matched to the simulation
        (as :func:`dipc.sim.swingup_controller`): the simulator's control rate, and its
        actuator limits unless ``[controller]`` sets its own ``u1_max`` / ``u2_max``."""
        return self._generic.make_controller()

    def run(self, engine: str = "auto") -> Trajectory:
        """Simulate: ``dipc.simulate`` with this scenario's controller, settings and seed."""
        traj = simulate(self.params, self.controller(), self.initial_state, self.duration,
                        config=self.sim, rng=np.random.default_rng(self.seed), engine=engine,
                        plant=self.plant_params)
        return self._recorded(traj)

    _FROZEN_KINDS = {"plant.kind": "dipc", "controller.kind": "albahkali"}
    _SECTIONS = _SECTIONS

    @staticmethod
    def _from_dict(data: dict) -> Scenario:
        return from_dict(data)

    # -- writing
    def to_dict(self) -> dict:
        """A plain dict in the scenario-file layout (what :func:`from_dict` reads)."""
        d = self._top_dict()
        d["params"] = {"preset": _preset_name(self.params), **self.params.as_dict()}
        if self.plant:
            d["plant"] = dict(self.plant)
        d["controller"] = self.config.as_dict()
        d["sim"] = self.sim.as_dict()
        if "rig" in d["sim"]:
            d["rig"] = d["sim"].pop("rig")
        return d

    _NOTES = {"params": "physical parameters, SI units (kg, m, kg·m², m/s²)",
              "plant": "the simulated plant: [params] with these changed (the controller "
                       "still believes [params])",
              "controller": "dipc.SwingUpConfig (paper: k1 = k2 = 1, k3 = 1000, alpha = 0.2)",
              "sim": "rates in Hz, limits in N, N·m, m and rad (inf = none), delay in samples",
              "rig": RIG_NOTE}

    def _head(self) -> list:
        return ["# state order (x, xd, th1, th1d, th2, th2d): m, m/s, rad, rad/s, rad, rad/s"]


def _plant_changes(plant, params: Params) -> tuple:
    """The ``plant`` of a scenario as ((field, value), …) in PARAM_FIELDS order, validated."""
    if isinstance(plant, Params):
        plant = {f: v for f, v in plant.as_dict().items() if v != getattr(params, f)}
    elif isinstance(plant, tuple) and all(isinstance(x, tuple) and len(x) == 2 for x in plant):
        plant = dict(plant)
    if not isinstance(plant, dict):
        raise _err("plant", plant, "a table of the plant's parameters that differ from [params], "
                                   "e.g. {m2 = 0.12}")
    plant = dict(plant)
    kind = plant.pop("kind", "dipc")
    if kind not in PLANT_KINDS:
        raise _err("plant.kind", kind, " or ".join(repr(k) for k in PLANT_KINDS)
                   + " (the only plant type so far)")
    return tuple(plant.items())   # (the keys and values checked by the generic scenario)


def _preset_name(params: Params) -> str:
    # none: "paper" (every field is written explicitly, so the base preset does not matter)
    return next((name for name, p in PRESETS.items() if p == params), "paper")


# --------------------------------------------------------------------------- reading

def from_dict(data: dict, source: str = ""):
    """Build a :class:`Scenario` from the file layout; every key checked (see module doc).

    A file that chooses another plant (``[plant] kind``) or controller (``[controller] kind``)
    than the paper's pair gives a :class:`dipc.plant_scenario.PlantScenario`."""
    if isinstance(data, dict) and plant_scenario.is_plant_scenario(data):
        return plant_scenario.from_dict(data, source)
    if isinstance(data, dict) and isinstance(data.get("controller"), dict) and "kind" in data["controller"]:
        data = {**data, "controller": {k: v for k, v in data["controller"].items() if k != "kind"}}
    return with_source(_from_dict, data, source)


def _from_dict(data: dict) -> Scenario:
    check_keys("", data, TOP_KEYS, _SECTIONS)
    kw = read_top(data, _initial_state)
    t = data.get("params", {})
    check_keys("params", t, PARAMS_KEYS, _SECTIONS)
    name = t.get("preset", "paper")
    if name not in PRESETS:
        raise _err("params.preset", name, "one of " + ", ".join(repr(k) for k in sorted(PRESETS)))
    over = {k: _number(f"params.{k}", v) for k, v in t.items() if k != "preset"}
    with prefixed("params."):
        kw["params"] = PRESETS[name].replace(**over)
    if "plant" in data:
        check_keys("plant", data["plant"], PLANT_KEYS, _SECTIONS)
        kw["plant"] = {k: v if k == "kind" else _number(f"plant.{k}", v)
                       for k, v in data["plant"].items()}
    kw["config"] = _controller(data.get("controller", {}))
    kw["sim"] = _sim(data.get("sim", {}))
    if "rig" in data:
        kw["sim"] = dataclasses.replace(kw["sim"], rig=_rig(data["rig"]))
    return Scenario(**kw)


def _initial_state(v) -> tuple:
    return _finite_state("initial_state", state_of(v, STATE_NAMES, example=_EXAMPLE))


_EXAMPLE = "0,0,1.45,0,-2*pi/3,0"


def parse_state(text: str, path: str = "initial_state") -> tuple:
    """``"x,xd,th1,th1d,th2,th2d"`` (numbers or expressions like ``-pi/2``) → 6 floats."""
    return _finite_state(path, state_of_text(text, STATE_NAMES, path, _EXAMPLE))


def _controller(t: dict) -> SwingUpConfig:
    """``[controller]`` read as every registered controller's settings are
    (:func:`dipc.core.settings.build` with SwingUpConfig's declared kinds)."""
    check_keys("controller", t, CONTROLLER_KEYS, _SECTIONS)
    return build(SwingUpConfig, t, registered_plant("dipc"))


def _sim(t: dict) -> SimConfig:
    check_keys("sim", t, SIM_KEYS, _SECTIONS)
    kw = read_sim(t, len(STATE_NAMES))
    with prefixed("sim."):
        return SimConfig(**kw)


def loads(text: str, source: str = "<string>") -> Scenario:
    """A scenario from TOML text."""
    return from_dict(toml_loads(text, source), source)


def load_scenario(path) -> Scenario:
    """Read a scenario file (TOML); raises :class:`dipc.ConfigError` on any problem."""
    path = Path(path)
    if not path.is_file():
        what = "a directory" if path.is_dir() else "no such file"
        raise ConfigError(f"scenario = {str(path)!r}: must be an existing TOML file ({what})")
    try:
        raw = path.read_bytes().decode("utf-8-sig")  # with or without a byte-order mark
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not a UTF-8 text file (is it a scenario TOML?)") from None
    if not raw.strip():
        raise ConfigError(f"scenario = {str(path)!r}: must set something (the file is empty; "
                          "without a scenario file the paper's run is the start)")
    return loads(raw, str(path))


def default_scenario() -> Scenario:
    """The paper's run (Sec. VI): PAPER parameters, start (34), 8 s, the default settings."""
    return Scenario(description="the paper's Sec. VI run")


def scenario_of(traj: Trajectory) -> Scenario:
    """Rebuild the scenario recorded in a trajectory written by :meth:`Scenario.run`."""
    rec = traj.scenario or {}
    ctrl = dict(rec.get("controller", {}))
    if ctrl.get("type", "SwingUpController") != "SwingUpController":
        raise _err("trajectory.scenario.controller.type", ctrl.get("type"),
                   "'SwingUpController' (other controllers have no scenario form)")
    ctrl = {k: v for k, v in ctrl.items() if k in CONTROLLER_KEYS}
    plant = dict(rec.get("params", {}))
    model = dict(rec.get("model_params", plant))   # recorded when the plant differs
    data = {"params": model, "controller": ctrl,
            "sim": {k: v for k, v in rec.get("sim", {}).items() if k in SIM_KEYS}}
    if rec.get("sim", {}).get("rig"):
        data["rig"] = dict(rec["sim"]["rig"])
    changed = {k: v for k, v in plant.items() if model.get(k) != v}
    if changed and not (data.get("rig") or {}).get("model_error"):   # (a model error redraws it)
        data["plant"] = changed
    data.update({k: rec[k] for k in ("initial_state", "duration", "seed", "description")
                 if k in rec})
    return from_dict(data, "trajectory scenario")


__all__ = ["Scenario", "load_scenario", "loads", "from_dict", "default_scenario", "scenario_of",
           "parse_state", "parse_number", "PAPER_START"]
