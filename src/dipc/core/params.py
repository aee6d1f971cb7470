"""Validated, frozen parameter sets for plants described by field names (the generated chains).

The DIPC keeps its own :class:`dipc.params.Params`; :class:`PlantParams` gives every other plant
the same face: attribute access, ``as_array()`` in kernel order, ``replace(**changes)``,
``as_dict()``, and validation on creation (every value a finite number; masses, lengths,
centre-of-mass distances, g and kf > 0, at least :data:`MIN_SIZE`; inertias, rotor inertias, gear ratios and friction ≥ 0).
"""

from __future__ import annotations

import functools
import math
import numbers

import numpy as np

from ..errors import ParameterError, field_error

#: the smallest mass [kg], length [m] or g [m/s²] a model may have: a size of 1e-300 is not a
#: physical one (it passed "> 0" and made a model whose dynamics underflow); inertias and
#: friction may still be 0
MIN_SIZE = 1e-6


def positive_size(name: str, value: float, unit: str) -> str | None:
    """The rule a parameter that must be > 0 breaks (None: it keeps it), for one line."""
    if value >= MIN_SIZE:
        return None
    return f"> 0 {unit} (at least {MIN_SIZE:g} {unit}: a physical size)".replace("  ", " ")


class PlantParams:
    """A plant's parameters: ``PlantParams(("m1", "l1", …), {"m1": "kg", …}, m1=0.5, …)``."""

    __slots__ = ("_fields", "_units", "_values")

    def __init__(self, fields: tuple[str, ...], units: dict[str, str], **values):
        if missing := [f for f in fields if f not in values]:
            raise field_error(ParameterError, missing[0], None, "given (a number)")
        if unknown := sorted(set(values) - set(fields)):
            raise field_error(ParameterError, unknown[0], values[unknown[0]], "one of " + ", ".join(fields))
        vals = {}
        for f in fields:
            v = values[f]
            if isinstance(v, bool) or not isinstance(v, numbers.Real):
                raise field_error(ParameterError, f, v, "a number")
            v = float(v)
            zero_ok = f[0] == "I" or f.startswith(("b", "cf", "gr"))   # inertias, friction, gears
            if f[0] == "I" and f[1:].isdigit() and math.isfinite(v):
                vals[f] = v   # a link's inertia: checked about its joint (below)
                continue
            if not (math.isfinite(v) and (v >= 0.0 if zero_ok else v > 0.0)):
                raise field_error(ParameterError, f, v, f"finite and {'≥' if zero_ok else '>'} 0 "
                                  f"{units.get(f, '')}".rstrip())
            if not zero_ok and (why := positive_size(f, v, units.get(f, ""))):
                raise field_error(ParameterError, f, v, why)
            vals[f] = v
        # a link's inertia I_k about its centre of mass may be negative so long as its inertia
        # about its own joint, I_k + m_k·d_k², is not: an identified model (DFKI's C.1 model 2.0
        # has r2 = 0.468 m on a 0.3 m link) is a set of base parameters, not always a physical link
        for f, v in vals.items():
            k = f[1:]
            floor = -vals.get("m" + k, 0.0) * vals.get("d" + k, 0.0) ** 2
            if f[0] == "I" and k.isdigit() and v < floor:
                raise field_error(ParameterError, f, v, f"≥ −m{k}·d{k}² = {floor:.6g} "
                                  f"{units.get(f, '')} (the link's inertia about its joint ≥ 0)".rstrip())
        object.__setattr__(self, "_fields", tuple(fields))
        object.__setattr__(self, "_units", dict(units))
        object.__setattr__(self, "_values", vals)

    def __getattr__(self, name):
        if name.startswith("_"):   # a slot not yet set (copy and pickle make an empty object)
            raise AttributeError(name)
        try:
            return self._values[name]
        except KeyError:
            raise AttributeError(name) from None

    def __reduce__(self):   # pickle and copy make the object again through the checks
        return functools.partial(type(self), **self._values), (self._fields, self._units)

    def __setattr__(self, name, value):
        raise AttributeError("plant parameters are frozen: use replace(**changes)")

    def __eq__(self, other):
        return isinstance(other, PlantParams) and self._values == other._values

    def __hash__(self):
        return hash(tuple(self._values.items()))

    def __repr__(self) -> str:
        return "PlantParams(" + ", ".join(f"{k}={v:g}" for k, v in self._values.items()) + ")"

    def replace(self, **changes) -> PlantParams:
        return PlantParams(self._fields, self._units, **{**self._values, **changes})

    def as_array(self) -> np.ndarray:
        return np.array([self._values[f] for f in self._fields], dtype=np.float64)

    def as_dict(self) -> dict[str, float]:
        return dict(self._values)
