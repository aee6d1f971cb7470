"""Every quantity a study can vary or fix: its name, kind, unit and default.

An *axis* is one scalar: a component of the start state (``start_th2``), a parameter of the
simulated plant (``plant_m2``) or of the controller's model (``model_m2``), a field of
:class:`~dipc.control.SwingUpConfig` (``k1``, ``alpha``, ``catch_level``, …), an LQR weight
(``lqr_q_th1``, ``lqr_r_scale``, …), a simulator setting (``u1_max``, ``rail``, ``delay``,
``control_rate``, …) or a noise level (``noise_th1``, ``noise_level``). The controller fields are
read from the dataclass, so a field added to :class:`SwingUpConfig` becomes an axis at once.

Vector shorthands (``start``, ``lqr_q``, ``lqr_r``, ``noise_std``) expand to their components.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from ..control import DEFAULT_Q, DEFAULT_R, SwingUpConfig
from ..model import STATE_NAMES as STATE
from ..model import STATE_UNITS
from ..params import PAPER, PAPER_START, PARAM_FIELDS, PARAM_UNITS
from ..sim import SimConfig

STATE_SYMBOLS = ("x", "ẋ", "θ₁", "θ̇₁", "θ₂", "θ̇₂")
PARAM_SYMBOLS = {"m0": "m₀", "m1": "m₁", "m2": "m₂", "l1": "l₁", "l2": "l₂", "d1": "d₁",
                 "d2": "d₂", "I1": "I₁", "I2": "I₂", "g": "g", "b0": "b₀"}
#: units and symbols of the SwingUpConfig fields (the laws: θ̈1 = −k3·θ̇1, ẍ = −k2·ẋ; k1 and
#: V = eᵀPe are pure numbers)
CONTROL_UNITS = {"k2": "1/s", "k3": "1/s", "alpha": "rad", "rest_tol": "rad/s",
                 "approach_wx": "rad/s", "approach_w1": "rad/s", "approach_ax_max": "m/s²",
                 "approach_a1_max": "rad/s²", "x_tol": "m", "xd_tol": "m/s", "phi_tol": "rad",
                 "a_min": "rad/s²", "t_stall": "s", "t_coast_max": "s", "top_margin": "J",
                 "u1_max": "N", "u2_max": "N·m"}
CONTROL_SYMBOLS = {"k1": "k₁", "k2": "k₂", "k3": "k₃", "alpha": "α", "k1_drain": "k₁ (drain)",
                   "phi_target": "φ target (× α)", "margin": "margin (× α)",
                   "catch_level": "catch level of V", "lost_level": "lost level of V",
                   "u1_max": "u₁ limit known to the controller",
                   "u2_max": "u₂ limit known to the controller"}

#: default noise profile for ``noise_level``: σ of an encoder-like sensor on each state
NOISE_PROFILE = (1e-3, 1e-2, 1e-3, 1e-2, 1e-3, 1e-2)

#: axes that exist in the study language but not (yet) in the plant
UNSUPPORTED = {} if "b0" in PARAM_FIELDS else {
    "cart_friction": "not yet supported: the plant has no cart friction yet (a viscous force "
                     "−b0·ẋ on the cart, Params.b0, is planned); remove this axis for now",
}
#: other names of axes (cart_friction is the plant's viscous cart friction b0 [N·s/m])
ALIASES = {"cart_friction": "plant_b0"} if "b0" in PARAM_FIELDS else {}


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


def _build() -> dict[str, Axis]:
    ax: dict[str, Axis] = {}
    for s, u, v, sym in zip(STATE, STATE_UNITS, PAPER_START, STATE_SYMBOLS, strict=True):
        ax[f"start_{s}"] = Axis(f"start_{s}", "float", "start", u, v, f"start state {s}",
                                f"{sym} at the start")
    for p in PARAM_FIELDS:
        ax[f"plant_{p}"] = Axis(f"plant_{p}", "float", "plant", PARAM_UNITS.get(p, ""), None,
                                f"{p} of the simulated plant (default: the model's)",
                                f"{PARAM_SYMBOLS.get(p, p)} of the plant")
    for p in PARAM_FIELDS:
        ax[f"model_{p}"] = Axis(f"model_{p}", "float", "model", PARAM_UNITS.get(p, ""),
                                getattr(PAPER, p), f"{p} of the controller's model",
                                f"{PARAM_SYMBOLS.get(p, p)} of the model")
    cfg = SwingUpConfig()
    for f in dataclasses.fields(SwingUpConfig):
        v = getattr(cfg, f.name)
        if f.name in ("lqr_q", "lqr_r") or isinstance(v, tuple):   # vectors: their own axes or none
            continue
        kind = ("bool" if isinstance(v, bool) else "str" if isinstance(v, str)
                else "int" if isinstance(v, int) else "float")
        ax[f.name] = Axis(f.name, kind, "control", CONTROL_UNITS.get(f.name, ""), v,
                          "SwingUpConfig." + f.name, CONTROL_SYMBOLS.get(f.name, ""))
    for s, q, sym in zip(STATE, DEFAULT_Q, STATE_SYMBOLS, strict=True):
        ax[f"lqr_q_{s}"] = Axis(f"lqr_q_{s}", "float", "lqr", "", q, f"LQR weight Q on {s}",
                                f"LQR weight Q on {sym}")
    for s, r, sym in zip(("u1", "u2"), DEFAULT_R, ("u₁", "u₂"), strict=True):
        ax[f"lqr_r_{s}"] = Axis(f"lqr_r_{s}", "float", "lqr", "", r, f"LQR weight R on {s}",
                                f"LQR weight R on {sym}")
    ax["lqr_q_scale"] = Axis("lqr_q_scale", "float", "lqr", "", 1.0, "factor on all of Q",
                             "factor on Q")
    ax["lqr_r_scale"] = Axis("lqr_r_scale", "float", "lqr", "", 1.0, "factor on all of R",
                             "factor on R")
    sim = SimConfig()
    units = {"control_rate": "Hz", "u1_max": "N", "u2_max": "N·m", "rail": "m",
             "delay": "samples", "substeps": ""}
    symbols = {"control_rate": "control rate", "substeps": "RK4 steps per sample",
               "u1_max": "u₁ limit", "u2_max": "u₂ limit", "rail": "rail half-length",
               "delay": "measurement delay"}
    for name in ("control_rate", "substeps", "u1_max", "u2_max", "rail", "delay"):
        v = getattr(sim, name)
        kind = "int" if name in ("delay", "substeps") else "float"
        ax[name] = Axis(name, kind, "sim", units[name], v, "SimConfig." + name, symbols[name])
    ax["profile"] = Axis("profile", "str", "sim", "", "", "a box applied to the run before its "
                         "other axes (dipc.boxes: realistic, or a box file; '' none)", "profile (box)")
    for s, u, sym in zip(STATE, STATE_UNITS, STATE_SYMBOLS, strict=True):
        ax[f"noise_{s}"] = Axis(f"noise_{s}", "float", "noise", u, 0.0,
                                f"σ of the measurement noise on {s}", f"noise σ on {sym}")
    ax["noise_level"] = Axis("noise_level", "float", "noise", "", 0.0,
                             "measurement noise as a multiple of noise_profile",
                             "noise level (× noise_profile)")
    return ax


AXES: dict[str, Axis] = _build()

#: vector shorthands: name -> component axes
VECTORS: dict[str, tuple[str, ...]] = {
    "start": tuple(f"start_{s}" for s in STATE),
    "lqr_q": tuple(f"lqr_q_{s}" for s in STATE),
    "lqr_r": ("lqr_r_u1", "lqr_r_u2"),
    "noise_std": tuple(f"noise_{s}" for s in STATE),
}

#: keys of [fixed] that are neither axes nor vectors
FIXED_ONLY = ("model", "noise_profile")


def order_key(name: str, table: AxisTable | None = None) -> int:
    """Position of an axis in its table (columns are written in this order)."""
    axes = AXES if table is None else table.axes
    try:
        return list(axes).index(name)
    except ValueError:
        return len(axes)


# --------------------------------------------------------------------------- any plant

@dataclass(frozen=True)
class AxisTable:
    """The axes of a study of one (plant, controller) pair, with its vector shorthands and the
    names of the plant's state entries. The paper's pair has :data:`AXES` (the 0.1 names);
    any other pair has the table :func:`table_for` builds from the plant's and the controller's
    declarations."""

    plant: str
    controller: str
    axes: dict
    vectors: dict
    state: tuple
    inputs: tuple
    noise_profile: tuple

    @property
    def paper_pair(self) -> bool:
        return self.plant == "dipc" and self.controller == "albahkali"

    def order_key(self, name: str) -> int:
        return order_key(name, self)


DIPC_TABLE = AxisTable("dipc", "albahkali", AXES, VECTORS, STATE, ("u1", "u2"), NOISE_PROFILE)


def table_for(plant: str = "dipc", controller: str | None = None) -> AxisTable:
    """The axis table of a study of ``plant`` under ``controller`` (registry names; the
    controller defaults to the paper's on the DIPC and to the LQR elsewhere).

    Built from the declarations alone: ``start_<s>`` per state entry (default: the plant's
    start), ``plant_<p>`` / ``model_<p>`` per parameter, every setting the controller declares
    (a vector setting ``q`` gives ``q_<s>`` per entry and the shorthand ``q``), the simulator's
    ``control_rate``, ``substeps``, ``<input>_max`` per input, ``rail`` (a plant with a cart) and
    ``delay``, and ``noise_<s>`` / ``noise_level``. So a plant or a controller registered
    anywhere has its study axes without a line here."""
    from ..core.registry import check_pair, controller_settings
    from ..core.registry import plant as registered_plant
    from ..core.settings import describe
    from ..plant_scenario import default_controller

    controller = controller or default_controller(plant)
    if plant == "dipc" and controller == "albahkali":
        return DIPC_TABLE
    pl = registered_plant(plant)
    check_pair(pl.name, controller)
    st, units, syms = pl.state.names, pl.state.units, pl.state.symbols
    ax: dict[str, Axis] = {}
    for s, u, v, sym in zip(st, units, pl.start, syms, strict=True):
        ax[f"start_{s}"] = Axis(f"start_{s}", "float", "start", u, float(v), f"start state {s}",
                                f"{sym} at the start")
    model = pl.params
    for p in pl.param_fields:
        ax[f"plant_{p}"] = Axis(f"plant_{p}", "float", "plant", "", None,
                                f"{p} of the simulated plant (default: the model's)", f"{p} of the plant")
    for p in pl.param_fields:
        ax[f"model_{p}"] = Axis(f"model_{p}", "float", "model", "", getattr(model, p),
                                f"{p} of the controller's model", f"{p} of the model")
    vectors: dict[str, tuple] = {"start": tuple(f"start_{s}" for s in st)}
    cls = controller_settings(controller)
    for info in (describe(cls, pl) if cls is not None else []):
        if info.is_vector:
            comps = []
            for c, v in zip(info.components, info.default, strict=True):
                name = f"{info.name}_{c}"
                ax[name] = Axis(name, "float", "control", info.unit, float(v),
                                f"{controller} setting {info.name}, entry {c}", f"{info.name} on {c}")
                comps.append(name)
            vectors[info.name] = tuple(comps)
        else:
            ax[info.name] = Axis(info.name, info.kind, "control", info.unit, info.default,
                                 f"{controller} setting {info.name}", info.symbol)
    from ..runs import RunSettings

    rs = RunSettings()
    ax["control_rate"] = Axis("control_rate", "float", "sim", "Hz", rs.control_rate,
                              "control rate", "control rate")
    ax["substeps"] = Axis("substeps", "int", "sim", "", rs.substeps, "RK4 steps per sample",
                          "RK4 steps per sample")
    for u, unit in zip(pl.inputs.names, pl.inputs.units, strict=True):
        ax[f"{u}_max"] = Axis(f"{u}_max", "float", "sim", unit, float("inf"), f"limit of {u}",
                              f"{u} limit")
    if "rail" in pl.limits:
        ax["rail"] = Axis("rail", "float", "sim", "m", float("inf"), "rail half-length",
                          "rail half-length")
    ax["delay"] = Axis("delay", "int", "sim", "samples", 0, "measurement delay", "measurement delay")
    for s, u, sym in zip(st, units, syms, strict=True):
        ax[f"noise_{s}"] = Axis(f"noise_{s}", "float", "noise", u, 0.0,
                                f"σ of the measurement noise on {s}", f"noise σ on {sym}")
    ax["noise_level"] = Axis("noise_level", "float", "noise", "", 0.0,
                             "measurement noise as a multiple of noise_profile",
                             "noise level (× noise_profile)")
    vectors["noise_std"] = tuple(f"noise_{s}" for s in st)
    profile = tuple(1e-2 if s.endswith("d") else 1e-3 for s in st)   # encoder-like, as the DIPC's
    return AxisTable(pl.name, controller, ax, vectors, tuple(st), tuple(pl.inputs.names), profile)
