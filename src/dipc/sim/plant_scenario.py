"""Scenario files of any plant and any controller of the registries, chosen by name.

A scenario whose ``[plant] kind`` is not ``"dipc"`` or whose ``[controller] kind`` is not
``"albahkali"`` (the paper's pair, :mod:`dipc.scenario`) is a :class:`PlantScenario`::

    description = "pendubot balance under the LQR"
    duration = 5.0
    seed = 0
    initial_state = ["pi/2 - 0.1", 0.0, 0.05, 0.0]  # the plant's state order (or a table)

    [plant]
    kind = "pendubot"          # dipc.plants(); more keys: the simulated plant's changes
    [params]
    preset = "dfki_c1"         # a preset of the plant; more keys: overrides of its fields
    [controller]
    kind = "lqr"               # dipc.controllers(); more keys: the settings it declares
    q = [10.0, 1.0, 10.0, 1.0]
    [sim]
    control_rate = 500.0       # also substeps, u1_max … (one per input), rail, joint1_limits,
                               # noise_std, delay, record_every

Every key is checked against the chosen plant and controller (their parameter names, state
names and declared settings), and every problem is a one-line :class:`~dipc.ConfigError`
naming the key path. :meth:`PlantScenario.to_toml` writes the whole scenario back; it loads
to an equal scenario.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._util.outdir import write_text
from .._util.values import (
    _err,
    _integer,
    _number,
    _numbers,
    _show,
    _toml_value,
    check_keys,
    close_key,
    set_dotted,
    state_of,
    state_of_text,
    toml_loads,
    unknown_key,
)
from .._version import __version__
from ..core.registry import check_pair, controller_settings
from ..core.registry import plant as registered_plant
from ..core.settings import build, values_of
from ..errors import ConfigError, DipcError, ParameterError, cut, prefixed, shown
from . import runs
from .checks import check_run_size
from .rig import from_table
from .runs import RunSettings

#: the controller a plant's scenario takes when ``[controller] kind`` is absent: one that does
#: the job from the plant's own start with its default settings (docs/decisions.md, "The
#: triple's default controller")
DEFAULT_CONTROLLERS = {"dipc": "albahkali", "triple": "impulse"}


def default_controller(plant_name: str) -> str:
    """The controller a scenario of ``plant_name`` takes when ``[controller] kind`` is absent:
    the paper's on the DIPC, the impulse–momentum swing-up on the triple (its start hangs, and
    the swing-up's defaults bring it up: a balance controller cannot), the generic LQR on any
    other plant (the pendubot's swing-up needs the dfki box's settings)."""
    return DEFAULT_CONTROLLERS.get(plant_name, "lqr")


def default_preset(pl) -> str:
    """The preset a scenario takes when ``[params] preset`` is absent: the paper's on the DIPC,
    the plant's default parameters elsewhere."""
    return "paper" if pl.name == "dipc" else "default"


TOP_KEYS = ("description", "duration", "seed", "initial_state", "params", "plant", "controller",
            "sim", "rig")


def sim_keys(plant) -> tuple:
    """The ``[sim]`` keys of a plant: the rate, substeps, one ``<input>_max`` per input, the
    rail (a plant with a cart), ``<joint>_limits`` per limited joint, noise, delay, recording."""
    keys = ["control_rate", "substeps"] + [f"{u}_max" for u in plant.inputs.names]
    if "rail" in plant.limits:
        keys.append("rail")
    keys += [f"{j}_limits" for j in sorted(plant.limits) if j != "rail"]
    return tuple(keys + ["noise_std", "delay", "record_every"])


class ScenarioFile:
    """What every scenario shares, the paper's (:class:`dipc.Scenario`) and any pair's
    (:class:`PlantScenario`): the top-level keys' checks, variants, the TOML writer and saving.
    A scenario class gives ``to_dict``, ``_head()`` (its comment lines), ``_NOTES`` (its
    sections in the order written, each with its comment) and ``_FROZEN_KINDS`` (the
    ``kind`` keys a change may not switch: another pair has other keys) and ``_from_dict``."""

    _NOTES: dict = {}
    _FROZEN_KINDS: dict = {}
    _SECTIONS: dict | None = None   # for an unknown key: the section whose key it is

    def _check_run(self) -> None:
        """``duration``, ``seed`` and ``description`` checked and kept in one form."""
        d = _number("duration", self.duration)
        if not (math.isfinite(d) and d > 0):
            raise _err("duration", self.duration, "a finite number of seconds > 0")
        object.__setattr__(self, "duration", d)
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise _err("seed", self.seed, "an integer ≥ 0")
        object.__setattr__(self, "seed", int(self.seed))
        if not isinstance(self.description, str):
            raise _err("description", self.description, "a string")

    def _top_dict(self) -> dict:
        """The top-level keys of ``to_dict`` (``description`` only when there is one)."""
        d = {"description": self.description} if self.description else {}
        d.update(duration=self.duration, seed=self.seed, initial_state=list(self.initial_state))
        return d

    def _recorded(self, traj):
        """``traj`` with the scenario's seed and description in its record."""
        traj.scenario["seed"] = self.seed
        if self.description:
            traj.scenario["description"] = self.description
        return traj

    def replace(self, **changes):
        """A copy with top-level fields changed, e.g. ``s.replace(duration=3.0)``."""
        return dataclasses.replace(self, **changes)

    def with_overrides(self, overrides: dict):
        """A copy with dotted keys changed and validated like a file, e.g.
        ``{"controller.k3": 500, "sim.control_rate": 500, "duration": 3}``."""
        for key, value in overrides.items():
            own = self._FROZEN_KINDS.get(key, value)
            if value != own:
                part = key.split(".")[0]
                raise _err(key, value, f"{own!r} in a change of this scenario (another {part} "
                           f"has other keys: start from it with --{part} or a scenario file's "
                           f"[{part}] kind)")
        data = self.to_dict()
        set_dotted(data, overrides, lambda k, v: unknown_key("", k, v, TOP_KEYS, self._SECTIONS))
        return type(self)._from_dict(data)

    def to_toml(self) -> str:
        """The whole scenario as TOML text (every setting written; loads back equal)."""
        d = self.to_dict()
        lines = [f"# dipc {__version__} scenario: dipc simulate --scenario THIS_FILE --out DIR",
                 *self._head()]
        lines += [f"{key} = {_toml_value(d[key])}"
                  for key in ("description", "duration", "seed", "initial_state") if key in d]
        for section, note in self._NOTES.items():
            if section in d:
                lines += ["", f"[{section}]  # {note}",
                          *(f"{k} = {_toml_value(v)}" for k, v in d[section].items())]
        return "\n".join(lines) + "\n"

    def save(self, path, overwrite: bool = False) -> Path:
        """Write :meth:`to_toml` to ``path``; refuses to overwrite unless ``overwrite``."""
        return write_text(path, self.to_toml(), overwrite)


def with_source(read, data: dict, source: str = ""):
    """``read(data)``, a problem's message prefixed with the file it is in (any of dipc's
    errors, kept of its class)."""
    try:
        return read(data)
    except DipcError as exc:
        if source:
            raise type(exc)(f"{source}: {exc}") from exc
        raise


def read_top(data: dict, state) -> dict:
    """The top-level keys of a scenario file as the class's keyword arguments (the class checks
    their values): ``state(value)`` reads ``initial_state``."""
    readers = {"description": lambda _, v: v, "duration": _number, "seed": _integer}
    kw = {k: read(k, data[k]) for k, read in readers.items() if k in data}
    if "initial_state" in data:
        kw["initial_state"] = state(data["initial_state"])
    return kw


RIG_NOTE = "the real rig (dipc.rig.Rig): sensors, estimator, actuators, friction"


@dataclass(frozen=True)
class PlantScenario(ScenarioFile):
    """One run of a registered plant under a registered controller, from a scenario file.

    ``plant`` and ``controller`` are registry names; ``preset`` the plant's parameter preset
    and ``params`` overrides of its fields (the controller's model); ``plant_changes`` the
    simulated plant's differences from that model; ``settings`` the controller's settings (the
    fields of the dataclass it declares); ``sim`` a :class:`dipc.runs.RunSettings`;
    ``initial_state`` in the plant's state order (default: the plant's start).
    """

    plant: str = "pendubot"
    controller: str = "lqr"
    preset: str = ""
    params: tuple = ()
    plant_changes: tuple = ()
    settings: tuple = ()
    sim: object = None
    initial_state: tuple | None = None
    duration: float = 5.0
    seed: int = 0
    description: str = ""

    def __post_init__(self) -> None:
        pl = registered_plant(self.plant)
        check_pair(pl.name, self.controller)
        if not self.preset:
            object.__setattr__(self, "preset", default_preset(pl))
        if self.preset not in pl.preset_names:
            raise _err("params.preset", self.preset, "a preset of the " + pl.name + ": "
                       + ", ".join(repr(k) for k in pl.preset_names))
        for path, changes in (("params", self.params), ("plant", self.plant_changes)):
            check_keys(path, dict(changes), pl.param_fields)
        with prefixed("params."):
            model = self.model_params   # the preset with the overrides, validated
        with prefixed("plant."):
            simulated = self.plant_params
        # kept as differences (an equal scenario is an equal value, however it was written)
        for name, new, old in (("params", model, pl.preset(self.preset)),
                               ("plant_changes", simulated, model)):
            object.__setattr__(self, name, tuple((f, getattr(new, f)) for f in pl.param_fields
                                                 if getattr(new, f) != getattr(old, f)))
        sim = RunSettings() if self.sim is None else self.sim
        if not isinstance(sim, RunSettings):
            raise _err("sim", type(sim).__name__, "a dipc.RunSettings")
        with prefixed("sim."):
            sim.for_plant(pl)
        # one number for all entries is kept as one per entry (one value, however written)
        sim = dataclasses.replace(
            sim, noise_std=None if sim.noise_std is None else tuple(sim.noise_array(pl).tolist()),
            u_max=None if sim.u_max is None else tuple(sim.u_max_array(pl).tolist()))
        object.__setattr__(self, "sim", sim)
        s0 = pl.start if self.initial_state is None else self.initial_state
        with prefixed(""):
            s0 = tuple(float(v) for v in pl.check_state(s0, "initial_state"))
        object.__setattr__(self, "initial_state", s0)
        lo, hi, why = sim.box(pl)
        for j, name in enumerate(pl.state.names):
            if not lo[j] <= s0[j] <= hi[j]:
                limit = next(k for k, v in pl.limits.items() if v == j)
                raise _err(f"initial_state.{name}", s0[j], f"on the rail, |{name}| ≤ sim.rail = "
                           f"{hi[j]:g} m" if limit == "rail" else
                           f"within sim.{limit}_limits = [{lo[j]:g}, {hi[j]:g}]")
        self._check_run()
        check_run_size(self.duration, sim, sim_prefix="sim.")
        st = self.controller_settings()   # every setting checked now, not at run time
        if st is not None:
            object.__setattr__(self, "settings", tuple(
                (k, tuple(v) if isinstance(v, list) else v) for k, v in values_of(st).items()
                if v is not None))
        try:
            self.make_controller()           # the controller's own checks (an LQR design, …)
        except ParameterError as exc:        # the model: no design for it
            raise ConfigError(f"params.{exc}") from None
        except DipcError as exc:
            msg = str(exc)
            raise ConfigError(msg if msg.startswith("controller") else f"controller.{msg}") from None

    # -- what the scenario describes
    @property
    def plant_object(self):
        return registered_plant(self.plant)

    @property
    def model_params(self):
        """The controller's model: the preset with ``params``."""
        base = self.plant_object.preset(self.preset)
        return base.replace(**dict(self.params)) if self.params else base

    @property
    def plant_params(self):
        """The simulated plant: the model with ``plant_changes``."""
        m = self.model_params
        return m.replace(**dict(self.plant_changes)) if self.plant_changes else m

    def controller_settings(self):
        """The controller's settings dataclass (None when it declares none)."""
        cls = controller_settings(self.controller)
        if cls is None:
            if self.settings:
                k, v = self.settings[0]
                raise _err(f"controller.{k}", v, f"absent: {self.controller!r} declares no settings")
            return None
        return build(cls, dict(self.settings), self.plant_object)

    def make_controller(self):
        """The controller, built for the model and the control rate."""
        return runs.build_controller(self.plant_object, self.controller, dict(self.settings),
                                     self.model_params, self.sim.control_rate)

    def run(self):
        """Simulate on the compiled loop (:func:`dipc.simulate_plant`)."""
        simulated = self.plant_params if self.plant_changes else None
        traj = runs.simulate_plant(self.plant_object, self.make_controller(), self.initial_state,
                                   self.duration, params=self.model_params, plant_params=simulated,
                                   settings=self.sim, rng=np.random.default_rng(self.seed))
        traj.scenario["controller"]["kind"] = self.controller
        traj.scenario["seed"] = self.seed   # (the record's keys in their 0.2 order)
        traj.scenario["preset"] = self.preset
        return self._recorded(traj)

    # -- writing
    def to_dict(self) -> dict:
        pl = self.plant_object
        d = self._top_dict()
        d["plant"] = {"kind": self.plant, **dict(self.plant_changes)}
        d["params"] = {"preset": self.preset, **self.model_params.as_dict()}
        st = self.controller_settings()
        d["controller"] = {"kind": self.controller, **({} if st is None else
                                                        {k: v for k, v in values_of(st).items()
                                                         if v is not None})}
        rs = self.sim
        d["sim"] = {"control_rate": rs.control_rate, "substeps": rs.substeps,
                    **{f"{u}_max": float(v) for u, v in zip(pl.inputs.names, rs.u_max_array(pl),
                                                            strict=True)},
                    **({"rail": rs.rail} if "rail" in pl.limits else {}),
                    **{f"{j}_limits": list(lim) for j, lim in rs.joint_limits},
                    "noise_std": rs.noise_array(pl).tolist(), "delay": rs.delay,
                    "record_every": rs.record_every}
        if rs.rig is not None:
            d["rig"] = rs.rig.as_dict()
        return d

    _NOTES = {"plant": "the plant (dipc.plants()); other keys: the simulated plant's changes "
                       "from [params]",
              "params": "the controller's model: a preset of the plant and its fields (SI)",
              "controller": "the controller (dipc.controllers()) and the settings it declares",
              "sim": "rate in Hz, input limits per input (inf = none), delay in samples",
              "rig": RIG_NOTE}

    def _head(self) -> list:
        pl = self.plant_object
        return [f"# {pl.name}: {pl.description}",
                f"# state order ({', '.join(pl.state.names)}): {', '.join(pl.state.units)}"]

    @staticmethod
    def _from_dict(data: dict) -> PlantScenario:
        return _from_dict(data)


def is_plant_scenario(data: dict) -> bool:
    """Whether a scenario's tables choose another pair than the paper's (DIPC + albahkali)."""
    plant, ctrl = data.get("plant", {}), data.get("controller", {})
    pk = plant.get("kind", "dipc") if isinstance(plant, dict) else "dipc"
    ck = ctrl.get("kind", default_controller(pk)) if isinstance(ctrl, dict) else default_controller(pk)
    return pk != "dipc" or ck != "albahkali"


def from_dict(data: dict, source: str = "") -> PlantScenario:
    return with_source(_from_dict, data, source)


def _from_dict(data: dict) -> PlantScenario:
    check_keys("", data, TOP_KEYS)
    plant_t = dict(data.get("plant", {}))
    kind, pl = _kind("plant", plant_t, "dipc", registered_plant, "a plant name (dipc.plants())")
    check_keys("plant", plant_t, ("kind",) + pl.param_fields)
    kw: dict = {"plant": kind,
                "plant_changes": tuple((k, _number(f"plant.{k}", v)) for k, v in plant_t.items())}
    params_t = dict(data.get("params", {}))
    check_keys("params", params_t, ("preset",) + pl.param_fields)
    kw["preset"] = params_t.pop("preset", default_preset(pl))
    if not isinstance(kw["preset"], str):
        raise _err("params.preset", kw["preset"], "a preset name")
    kw["params"] = tuple((k, _number(f"params.{k}", v)) for k, v in params_t.items())
    ctrl_t = dict(data.get("controller", {}))
    kw["controller"] = _kind("controller", ctrl_t, default_controller(kind),
                             lambda ck: check_pair(kind, ck), "a controller name (dipc.controllers())")[0]
    kw["settings"] = tuple(ctrl_t.items())
    kw["sim"] = _sim(dict(data.get("sim", {})), pl)
    if "rig" in data:
        kw["sim"] = dataclasses.replace(kw["sim"], rig=from_table(dict(data["rig"])))
        kw["sim"].for_plant(pl)
    kw.update(read_top(data, lambda v: _initial_state(v, pl)))
    return PlantScenario(**kw)


def _kind(section: str, table: dict, default: str, check, what: str) -> tuple:
    """``[section] kind`` popped from ``table`` (a table: checked), ``default`` when absent: a
    name (``what``) that ``check`` accepts, its refusal under the key's path; with what
    ``check`` returned."""
    check_keys(section, table, tuple(table))
    kind = table.pop("kind", default)
    if not isinstance(kind, str):
        raise _err(f"{section}.kind", kind, what)
    try:
        return kind, check(kind)
    except DipcError as exc:
        raise ConfigError(f"{section}.kind = {kind!r}: {str(exc).split(': ', 1)[-1]}") from None


def read_sim(t: dict, n_state: int) -> dict:
    """A ``[sim]`` table read by its keys' kinds (its values' ranges are the settings class's to
    check): ``substeps``, ``delay``, ``record_every`` integers, ``*_limits`` pairs (numbers or
    expressions of pi), ``noise_std`` one number or ``n_state``, the rest numbers. The one
    reader of both faces' tables, whose keys the caller has checked)."""
    kw: dict = {}
    for k, v in t.items():
        path = f"sim.{k}"
        if k in ("substeps", "delay", "record_every"):
            kw[k] = _integer(path, v)
        elif k.endswith("_limits"):
            kw[k] = _numbers(path, v, 2, expr=True)
        elif k == "noise_std":
            kw[k] = _numbers(path, v, n_state) if isinstance(v, (list, tuple)) else _number(path, v)
        else:
            kw[k] = _number(path, v)
    return kw


def _sim(t: dict, pl):
    check_keys("sim", t, sim_keys(pl))
    kw = read_sim(t, pl.n_state)
    kw["u_max"] = tuple(kw.pop(f"{u}_max", math.inf) for u in pl.inputs.names)  # (all inf: None)
    limits = {k[:-7]: kw.pop(k) for k in list(kw) if k.endswith("_limits")}
    if limits:
        kw["joint_limits"] = tuple(limits.items())
    try:
        return RunSettings(**kw).for_plant(pl)
    except DipcError as exc:   # u_max is written one per input: u1_max, …
        msg = str(exc)
        raise ConfigError("sim." + ("u*" + msg[1:] if msg.startswith("u_max") else msg)) from None


def _initial_state(v, pl) -> tuple:
    return state_of(v, pl.state.names)


def parse_state(text: str, pl, path: str = "initial_state") -> tuple:
    """``"a,b,…"`` (numbers or expressions like ``-pi/2``) → the plant's state."""
    return state_of_text(text, pl.state.names, path)


#: the largest parameter file read [B] (a few hundred bytes are usual; a 100 MB one ran the
#: key suggestion out of memory)
MAX_PARAMS_FILE = 1_000_000


def load_params_file(path, pl) -> dict:
    """A parameter file (``--params FILE``): a TOML file whose top-level keys are the plant's
    parameter names (and optionally ``preset``, the set the others change), or DFKI's
    ``model_parameters.yml`` (``.yml``/``.yaml``, :mod:`dipc.dfki_files`) for the two-link arm.
    Returns the ``[params]`` table it stands for."""
    p = Path(path)
    from ..hardware.dfki_files import is_model_file, read_model

    if is_model_file(p):
        model = read_model(p)
        if set(model.params) != set(pl.param_fields):
            raise ConfigError(f"--params {p}: a DFKI model_parameters.yml is for the two-link "
                              f"arm (double_pendulum, pendubot, acrobot), not {pl.name}")
        return dict(model.params)
    try:
        size = p.stat().st_size
        if size > MAX_PARAMS_FILE:
            raise ConfigError(f"--params = {shown(str(p))}: must be a parameter file of at most "
                              f"{MAX_PARAMS_FILE:,} bytes (it has {size:,}: a parameter file is "
                              "a few lines)")
        text = p.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"--params = {str(p)!r}: must be a readable TOML file ({exc})") from None
    data = toml_loads(text, f"--params = {str(p)!r}")
    out = {}
    for k, v in data.items():
        if isinstance(v, dict) and k in ("source", "meta"):
            continue   # a description of where the values come from
        if k != "preset" and k not in pl.param_fields:
            close = close_key(k, pl.param_fields)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ConfigError(f"--params {p}: {cut(k)} = "
                              f"{_show(v)}: unknown key{hint} (a parameter "
                              f"file's keys are the {pl.name}'s parameter names: "
                              f"{', '.join(pl.param_fields)}, and optionally preset)")
        try:
            out[k] = v if k == "preset" else _number(k, v)
        except ConfigError as exc:
            raise ConfigError(f"--params {p}: {exc}") from None
    if not out:
        raise ConfigError(f"--params = {str(p)!r}: must hold at least one parameter (the "
                          f"{pl.name}'s: {', '.join(pl.param_fields)}) or preset = NAME (this "
                          "file sets none)")
    return out


__all__ = ["PlantScenario", "from_dict", "is_plant_scenario", "sim_keys", "load_params_file",
           "parse_state"]
