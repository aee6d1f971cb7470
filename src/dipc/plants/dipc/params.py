"""Physical parameters of the DIPC, validated on creation, and the paper's preset ``PAPER``.

Symbols follow the paper's nomenclature: ``m0`` cart mass, ``m1``/``m2`` link masses, ``l1``/``l2``
link lengths, ``d1``/``d2`` joint-to-centre-of-mass distances, ``I1``/``I2`` inertias about the
centres of mass, ``g`` gravity. SI units (kg, m, kg·m², m/s²).
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np

from ...core.params import positive_size
from ...errors import DipcWarning, ParameterError, field_error

#: Order of the fields in :meth:`Params.as_array` (the compiled kernels index this array).
PARAM_FIELDS = ("m0", "m1", "m2", "l1", "l2", "d1", "d2", "I1", "I2", "g", "b0")

#: the unit of each parameter
PARAM_UNITS = {"m0": "kg", "m1": "kg", "m2": "kg", "l1": "m", "l2": "m", "d1": "m", "d2": "m",
               "I1": "kg·m²", "I2": "kg·m²", "g": "m/s²", "b0": "N·s/m"}


#: the centre-of-mass warnings already given in this process (d1 > l1, d2 > l2: one each)
_WARNED: set = set()


@dataclasses.dataclass(frozen=True)
class Params:
    """Physical parameters of the cart and the two links (Sec. II, nomenclature).

    ``b0`` is a viscous friction coefficient of the cart on its rail [N·s/m] (not in the paper,
    which assumes no friction: default 0): the cart feels −b0·ẋ.

    Validated on creation: every value a finite number (a string such as ``'1.5'`` is refused),
    masses, lengths and g > 0 (at least :data:`dipc.core.params.MIN_SIZE`, 1e-6 in SI units), inertias and b0 ≥ 0. A centre of mass beyond the link's far
    joint (``d1 > l1``, ``d2 > l2``) gives a :class:`~dipc.errors.DipcWarning`, not an error: it
    is physically possible for a link that extends past its joint (a counterweight), but more
    often a typo (once per process and link, so a study that sweeps d1 past l1 warns once). ``l2`` does not enter the dynamics (only drawings and the tip position use it).
    Use :meth:`replace` for variants, e.g. ``PAPER.replace(l1=0.395)``.
    """

    m0: float
    m1: float
    m2: float
    l1: float
    l2: float
    d1: float
    d2: float
    I1: float
    I2: float
    g: float = 9.81
    b0: float = 0.0

    def __post_init__(self) -> None:
        for name in PARAM_FIELDS:
            raw = getattr(self, name)
            if isinstance(raw, (str, bytes)):
                raise field_error(ParameterError, name, raw, f"a number in {PARAM_UNITS[name]} (not a string)")
            if isinstance(raw, bool):
                raise field_error(ParameterError, name, raw, "a number")
            try:
                value = float(raw)
            except (TypeError, ValueError):
                raise field_error(ParameterError, name, raw, "a number") from None
            if not math.isfinite(value):
                raise field_error(ParameterError, name, raw, "finite")
            if name.startswith("I") or name == "b0":
                if value < 0.0:
                    raise field_error(ParameterError, name, raw, f"≥ 0 {PARAM_UNITS[name]}")
            elif value <= 0.0:
                raise field_error(ParameterError, name, raw, f"> 0 {PARAM_UNITS[name]}")
            elif why := positive_size(name, value, PARAM_UNITS[name]):
                raise field_error(ParameterError, name, raw, why)
            object.__setattr__(self, name, value)
        for d, length, link, end in (("d1", "l1", "link 1", "joint 2"), ("d2", "l2", "link 2", "its tip")):
            if getattr(self, d) > getattr(self, length) and d not in _WARNED:
                _WARNED.add(d)  # once per process: a study sweeping d1 past l1 warns once
                warnings.warn(DipcWarning(
                    f"{d} = {getattr(self, d):g} m > {length} = {getattr(self, length):g} m puts "
                    f"{link}'s centre of mass beyond {end}: right only for a link that extends past "
                    f"it (a counterweight); otherwise check {d} and {length}"), stacklevel=3)

    def replace(self, **changes: float) -> Params:
        """A copy with some fields changed (validated again)."""
        if unknown := sorted(set(changes) - set(PARAM_FIELDS)):
            raise field_error(ParameterError, unknown[0], changes[unknown[0]],
                              "one of " + ", ".join(PARAM_FIELDS))
        return dataclasses.replace(self, **changes)

    def as_array(self) -> np.ndarray:
        """The parameters as a float64 array in :data:`PARAM_FIELDS` order (for the kernels)."""
        return np.array([getattr(self, f) for f in PARAM_FIELDS], dtype=np.float64)

    def as_dict(self) -> dict[str, float]:
        return {f: getattr(self, f) for f in PARAM_FIELDS}

    @property
    def E2T(self) -> float:
        """E2T = m2·g·(l1 + d2) [J]: potential energy of link 2 at (θ1, θ2) = (π/2, 0)."""
        return self.m2 * self.g * (self.l1 + self.d2)


#: Sec. VI of the paper (parameters from Rubi et al. with lumped joint masses).
#: The paper prints "I_2 = 0.395 m": that entry is l2, a length (ERRATA item 6), and the paper
#: never prints l1. l1 = 0.390 m is the value consistent with the printed E2T = 0.615087 J and
#: with d1, I1, d2, I2 for 0.08 kg rods with lumped masses; see docs/errata.md, item 6.
PAPER = Params(m0=1.1, m1=0.2, m2=0.1, l1=0.390, l2=0.395, d1=0.312, d2=0.237,
               I1=0.0028392, I2=0.00166427, g=9.81)

#: The paper's start state (34): (x, ẋ, θ1, θ̇1, θ2, θ̇2) = (0, 0, 1.45, 0, −2π/3, 0).
PAPER_START = (0.0, 0.0, 1.45, 0.0, -2.0 * math.pi / 3.0, 0.0)

PRESETS: dict[str, Params] = {"paper": PAPER}


def preset(name: str) -> Params:
    """A named parameter preset (``"paper"``)."""
    if name not in PRESETS:
        raise field_error(ParameterError, "preset", name, "one of " + ", ".join(sorted(PRESETS)))
    return PRESETS[name]
