"""Every quantity a study can vary or fix: its name, kind, unit and default.

An *axis* is one scalar (``start_th2``, ``plant_m2``, ``model_m2``, a controller setting such as
``k1``, an LQR weight ``lqr_q_th1``, a simulator setting such as ``rail``, a noise level
``noise_th1``); vector shorthands (``start``, ``lqr_q``, ``noise_std``, …) expand to their
components. :func:`table_for` builds the axes of any (plant, controller) pair from the
declarations, so a setting added to a controller's declaration becomes an axis at once.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

from ..control import SwingUpConfig
from ..core.registry import check_pair, controller_settings
from ..core.registry import plant as registered_plant
from ..core.settings import describe
from ..model import STATE_NAMES as STATE
from ..params import PARAM_FIELDS, PARAM_UNITS
from ..sim import SimConfig
from ..sim.plant_scenario import default_controller
from ..sim.runs import RunSettings

STATE_SYMBOLS = ("x", "ẋ", "θ₁", "θ̇₁", "θ₂", "θ̇₂")
PARAM_SYMBOLS = {"m0": "m₀", "m1": "m₁", "m2": "m₂", "l1": "l₁", "l2": "l₂", "d1": "d₁",
                 "d2": "d₂", "I1": "I₁", "I2": "I₂", "g": "g", "b0": "b₀"}
#: units and symbols of the SwingUpConfig fields (the laws: θ̈1 = −k3·θ̇1, ẍ = −k2·ẋ; k1 and
#: V = eᵀPe are pure numbers)
CONTROL_UNITS = {"k2": "1/s", "k3": "1/s", "alpha": "rad", "rest_tol": "rad/s",
                 "approach_wx": "rad/s", "approach_w1": "rad/s", "approach_ax_max": "m/s²",
                 "approach_a1_max": "rad/s²", "x_tol": "m", "xd_tol": "m/s", "phi_tol": "rad",
                 "a_min": "rad/s²", "t_stall": "s", "t_coast_max": "s", "top_margin": "J"}
CONTROL_SYMBOLS = {"k1": "k₁", "k2": "k₂", "k3": "k₃", "alpha": "α", "k1_drain": "k₁ (drain)",
                   "phi_target": "φ target (× α)", "margin": "margin (× α)",
                   "catch_level": "catch level of V", "lost_level": "lost level of V"}

#: other names of the paper's pair's axes (cart_friction is the plant's viscous cart friction
#: b0 [N·s/m])
ALIASES = {"cart_friction": "plant_b0"}


@dataclass(frozen=True)
class Axis:
    name: str
    kind: str       # "float", "int", "bool", "str"
    group: str      # start, plant, model, control, lqr, sim, noise
    unit: str
    default: object  # None for plant_* (= the model's value)
    doc: str = ""
    symbol: str = ""  # how figures name it (with the unit: label())

    def label(self, rel: bool = False) -> str:
        """The axis title of a figure: symbol and unit (``α [rad]``, ``m₂ of the plant
        change [%]`` for a relative axis)."""
        sym = self.symbol or self.name
        if rel:
            return f"{sym} change [%]"
        return f"{sym} [{self.unit}]" if self.unit else sym


_CONFIG_FIELDS = {f.name for f in dataclasses.fields(SwingUpConfig)}


def _paper_words(ax: dict) -> dict:
    """The 0.1 table's units, symbols and descriptions for the paper's pair (the generic
    builder names the same axes with the registry's words), and its own axes: the factors on
    Q and R and the profile."""
    sim = SimConfig()
    sim_symbols = {"u1_max": "u₁ limit", "u2_max": "u₂ limit"}   # (else: the generic words)
    out = {}
    for name, a in ax.items():
        group, _, rest = name.partition("_")
        kw: dict = {}
        if group in ("start", "noise") and rest in STATE:
            sym = STATE_SYMBOLS[STATE.index(rest)]
            kw["symbol"] = f"{sym} at the start" if group == "start" else f"noise σ on {sym}"
        elif group in ("plant", "model") and rest in PARAM_FIELDS:
            kw = {"unit": PARAM_UNITS.get(rest, ""),
                  "symbol": f"{PARAM_SYMBOLS.get(rest, rest)} of the {group}"}
        elif name.startswith(("lqr_q_", "lqr_r_")):
            comp = name[6:]
            sym = dict(zip(STATE + ("u1", "u2"), STATE_SYMBOLS + ("u₁", "u₂"), strict=True))[comp]
            w = f"LQR weight {name[4].upper()} on "
            kw = {"group": "lqr", "doc": w + comp, "symbol": w + sym}
        elif a.group == "sim":
            kw = {"doc": "SimConfig." + name, "symbol": sim_symbols.get(name, a.symbol),
                  "default": getattr(sim, name)}
        elif name in _CONFIG_FIELDS:
            kw = {"unit": CONTROL_UNITS.get(name, ""), "doc": "SwingUpConfig." + name,
                  "symbol": CONTROL_SYMBOLS.get(name, "")}
        out[name] = dataclasses.replace(a, **kw)
        if name == "lqr_r_u2":
            for m in ("q", "r"):
                out[f"lqr_{m}_scale"] = Axis(f"lqr_{m}_scale", "float", "lqr", "", 1.0,
                                             f"factor on all of {m.upper()}", f"factor on {m.upper()}")
        if name == "delay":
            out["profile"] = Axis("profile", "str", "sim", "", "", "a box applied to the run "
                                  "before its other axes (dipc.boxes: realistic, or a box file; "
                                  "'' none)", "profile (box)")
    return out


# --------------------------------------------------------------------------- the tables

@dataclass(frozen=True)
class AxisTable:
    """The axes of a study of one (plant, controller) pair, with its vector shorthands, the
    names of the plant's state entries and inputs, the ``noise_level`` profile and other names
    of axes (``aliases``). Every pair's table is made by :func:`table_for`."""

    plant: str
    controller: str
    axes: dict
    vectors: dict
    state: tuple
    inputs: tuple
    noise_profile: tuple
    aliases: dict = dataclasses.field(default_factory=dict)

    @property
    def paper_pair(self) -> bool:
        return self.plant == "dipc" and self.controller == "albahkali"

    def order_key(self, name: str) -> int:
        """Position of an axis in the table (columns are written in this order)."""
        return list(self.axes).index(name) if name in self.axes else len(self.axes)


def table_for(plant: str = "dipc", controller: str | None = None) -> AxisTable:
    """The axis table of a study of ``plant`` under ``controller`` (registry names; the
    controller defaults to the paper's on the DIPC and to the LQR elsewhere).

    Built from the declarations alone: ``start_<s>`` per state entry (default: the plant's
    start), ``plant_<p>`` / ``model_<p>`` per parameter, every setting the controller declares
    (its scalars, then per vector setting ``q`` the entries ``q_<s>`` and the shorthand ``q``),
    the simulator's ``control_rate``, ``substeps``, ``<input>_max`` per input, ``rail`` (a plant
    with a cart) and ``delay``, and ``noise_<s>`` / ``noise_level``. So a plant or a controller
    registered anywhere has its study axes without a line here. The paper's pair keeps the 0.1
    table's words and its own axes (:func:`_paper_words`) and the alias ``cart_friction``."""
    controller = controller or default_controller(plant)
    pl = registered_plant(plant)
    check_pair(pl.name, controller)
    return _build(pl, controller)


@functools.cache
def _build(pl, controller: str) -> AxisTable:
    st, units, syms = pl.state.names, pl.state.units, pl.state.symbols
    ax: dict[str, Axis] = {}

    def add(name, kind, group, unit, default, doc, symbol=None):
        ax[name] = Axis(name, kind, group, unit, default, doc, doc if symbol is None else symbol)

    for s, u, v, sym in zip(st, units, pl.start, syms, strict=True):
        add(f"start_{s}", "float", "start", u, float(v), f"start state {s}", f"{sym} at the start")
    for p in pl.param_fields:
        add(f"plant_{p}", "float", "plant", "", None,
            f"{p} of the simulated plant (default: the model's)", f"{p} of the plant")
    for p in pl.param_fields:
        add(f"model_{p}", "float", "model", "", getattr(pl.params, p),
            f"{p} of the controller's model", f"{p} of the model")
    vectors: dict[str, tuple] = {"start": tuple(f"start_{s}" for s in st)}
    _settings(ax, vectors, pl, controller)
    rs = RunSettings()
    add("control_rate", "float", "sim", "Hz", rs.control_rate, "control rate")
    add("substeps", "int", "sim", "", rs.substeps, "RK4 steps per sample")
    for u, unit in zip(pl.inputs.names, pl.inputs.units, strict=True):
        add(f"{u}_max", "float", "sim", unit, float("inf"), f"limit of {u}", f"{u} limit")
    if "rail" in pl.limits:
        add("rail", "float", "sim", "m", float("inf"), "rail half-length")
    add("delay", "int", "sim", "samples", 0, "measurement delay")
    for s, u, sym in zip(st, units, syms, strict=True):
        add(f"noise_{s}", "float", "noise", u, 0.0, f"σ of the measurement noise on {s}",
            f"noise σ on {sym}")
    add("noise_level", "float", "noise", "", 0.0, "measurement noise as a multiple of "
        "noise_profile", "noise level (× noise_profile)")
    vectors["noise_std"] = tuple(f"noise_{s}" for s in st)
    profile = tuple(1e-2 if s.endswith("d") else 1e-3 for s in st)   # encoder-like, as the DIPC's
    table = AxisTable(pl.name, controller, ax, vectors, tuple(st), tuple(pl.inputs.names), profile)
    if not table.paper_pair:
        return table
    return dataclasses.replace(table, axes=_paper_words(ax), aliases=dict(ALIASES))


def _settings(ax: dict, vectors: dict, pl, controller: str) -> None:
    """The controller's declared settings as axes: the scalars, then the vectors' entries."""
    cls = controller_settings(controller)
    infos = describe(cls, pl) if cls is not None else []
    for info in sorted(infos, key=lambda i: i.is_vector):   # (a stable sort: scalars first)
        if not info.is_vector:
            ax[info.name] = Axis(info.name, info.kind, "control", info.unit, info.default,
                                 f"{controller} setting {info.name}", info.symbol)
            continue
        vectors[info.name] = tuple(f"{info.name}_{c}" for c in info.components)
        for c, name, v in zip(info.components, vectors[info.name], info.default, strict=True):
            ax[name] = Axis(name, "float", "control", info.unit, float(v),
                            f"{controller} setting {info.name}, entry {c}", f"{info.name} on {c}")


#: the paper's pair's table (the 0.1 names), its axes and vector shorthands
DIPC_TABLE = table_for("dipc", "albahkali")
AXES: dict[str, Axis] = DIPC_TABLE.axes
VECTORS: dict[str, tuple[str, ...]] = DIPC_TABLE.vectors
#: the DIPC's noise profile for ``noise_level``: σ of an encoder-like sensor on each state
NOISE_PROFILE = DIPC_TABLE.noise_profile

#: keys of [fixed] that are neither axes nor vectors
FIXED_ONLY = ("model", "noise_profile")
