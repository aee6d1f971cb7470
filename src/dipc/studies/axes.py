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
import math
from dataclasses import dataclass

from ..control import DEFAULT_Q, DEFAULT_R, SwingUpConfig
from ..params import PAPER, PARAM_FIELDS
from ..sim import SimConfig

STATE = ("x", "xd", "th1", "th1d", "th2", "th2d")
STATE_UNITS = ("m", "m/s", "rad", "rad/s", "rad", "rad/s")
PARAM_UNITS = {"m0": "kg", "m1": "kg", "m2": "kg", "l1": "m", "l2": "m", "d1": "m", "d2": "m",
               "I1": "kg·m²", "I2": "kg·m²", "g": "m/s²", "b0": "N·s/m"}

#: The paper's start state (34), the default start of every run.
PAPER_START = (0.0, 0.0, 1.45, 0.0, -2.0 * math.pi / 3.0, 0.0)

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


def _build() -> dict[str, Axis]:
    ax: dict[str, Axis] = {}
    for s, u, v in zip(STATE, STATE_UNITS, PAPER_START, strict=True):
        ax[f"start_{s}"] = Axis(f"start_{s}", "float", "start", u, v, f"start state {s}")
    for p in PARAM_FIELDS:
        ax[f"plant_{p}"] = Axis(f"plant_{p}", "float", "plant", PARAM_UNITS.get(p, ""), None,
                                f"{p} of the simulated plant (default: the model's)")
    for p in PARAM_FIELDS:
        ax[f"model_{p}"] = Axis(f"model_{p}", "float", "model", PARAM_UNITS.get(p, ""),
                                getattr(PAPER, p), f"{p} of the controller's model")
    cfg = SwingUpConfig()
    for f in dataclasses.fields(SwingUpConfig):
        if f.name in ("lqr_q", "lqr_r"):
            continue
        v = getattr(cfg, f.name)
        kind = ("bool" if isinstance(v, bool) else "str" if isinstance(v, str)
                else "int" if isinstance(v, int) else "float")
        ax[f.name] = Axis(f.name, kind, "control", "", v, "SwingUpConfig." + f.name)
    for s, q in zip(STATE, DEFAULT_Q, strict=True):
        ax[f"lqr_q_{s}"] = Axis(f"lqr_q_{s}", "float", "lqr", "", q, f"LQR weight Q on {s}")
    for s, r in zip(("u1", "u2"), DEFAULT_R, strict=True):
        ax[f"lqr_r_{s}"] = Axis(f"lqr_r_{s}", "float", "lqr", "", r, f"LQR weight R on {s}")
    ax["lqr_q_scale"] = Axis("lqr_q_scale", "float", "lqr", "", 1.0, "factor on all of Q")
    ax["lqr_r_scale"] = Axis("lqr_r_scale", "float", "lqr", "", 1.0, "factor on all of R")
    sim = SimConfig()
    units = {"control_rate": "Hz", "u1_max": "N", "u2_max": "N·m", "rail": "m",
             "delay": "samples", "substeps": ""}
    for name in ("control_rate", "substeps", "u1_max", "u2_max", "rail", "delay"):
        v = getattr(sim, name)
        kind = "int" if name in ("delay", "substeps") else "float"
        ax[name] = Axis(name, kind, "sim", units[name], v, "SimConfig." + name)
    for s, u in zip(STATE, STATE_UNITS, strict=True):
        ax[f"noise_{s}"] = Axis(f"noise_{s}", "float", "noise", u, 0.0,
                                f"σ of the measurement noise on {s}")
    ax["noise_level"] = Axis("noise_level", "float", "noise", "", 0.0,
                             "measurement noise as a multiple of noise_profile")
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


def order_key(name: str) -> int:
    """Position of an axis in the registry (columns are written in this order)."""
    try:
        return list(AXES).index(name)
    except ValueError:
        return len(AXES)
