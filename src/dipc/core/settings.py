"""A controller's settings, declared once as a dataclass, read by scenarios, the CLI and studies.

A controller registered with ``register_controller(name, factory, settings=Cls)`` declares its
settings as the fields of the dataclass ``Cls``. Every scalar field (a number, a bool or a string)
is a setting of that name; a field made with :func:`per_state` or :func:`per_input` holds one
number per state entry or per input of the plant (its default ``None`` means "``fill`` in every
entry"), and becomes one study axis per entry, ``<field>_<entry>`` (``q_th1``, ``r_u1``). Nothing
else needs to know the controller: ``[controller] kind = NAME`` in a scenario, ``--controller
NAME --set controller.FIELD=…`` and a study's axes all come from this declaration.

:func:`describe` lists the settings of a class for a plant; :func:`build` validates a mapping of
values and makes the dataclass (each problem a one-line :class:`~dipc.ConfigError` naming the
key and what is allowed).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from .._util.values import close_key
from ..errors import ConfigError, DipcError, field_error


def per_state(fill: float, unit: str = "", doc: str = ""):
    """A field with one number per state entry (``None``: ``fill`` everywhere)."""
    return field(default=None, metadata={"per": "state", "fill": float(fill), "unit": unit,
                                         "doc": doc})


def per_input(fill: float, unit: str = "", doc: str = ""):
    """A field with one number per input of the plant (``None``: ``fill`` everywhere)."""
    return field(default=None, metadata={"per": "input", "fill": float(fill), "unit": unit,
                                         "doc": doc})


def setting(default, unit: str = "", doc: str = "", symbol: str = ""):
    """A scalar field with its unit and a line of documentation (read by the study axes)."""
    return field(default=default, metadata={"unit": unit, "doc": doc, "symbol": symbol})


@dataclass(frozen=True)
class SettingInfo:
    """One declared setting: ``components`` are the entry names of a vector (else empty)."""

    name: str
    kind: str            # "float", "int", "bool", "str" (a vector's components are floats)
    default: object      # a scalar, or the tuple of a vector's values
    unit: str = ""
    doc: str = ""
    symbol: str = ""
    components: tuple = ()

    @property
    def is_vector(self) -> bool:
        return bool(self.components)


#: a scalar setting's kind by its default's type (anything else, None too: "float")
_KINDS = {bool: "bool", str: "str", int: "int"}
#: the types a bool or str setting takes, and the rule its error names
_TYPED = {"bool": ((bool, np.bool_), "true or false"), "str": (str, "a string")}


def describe(cls, plant) -> list[SettingInfo]:
    """The settings of the dataclass ``cls`` for ``plant``, in field order. Fields whose
    default is neither a scalar nor declared per state / per input (e.g. a tuple of a fixed
    length) are vectors of their default's length, their components numbered ``_0``, ``_1``…"""
    out = []
    for f in dataclasses.fields(cls):
        md = f.metadata or {}
        unit, doc, sym = md.get("unit", ""), md.get("doc", ""), md.get("symbol", "")
        if (per := md.get("per")) is not None:
            names = plant.state.names if per == "state" else plant.inputs.names
            given = f.default if isinstance(f.default, tuple) and len(f.default) == len(names) else ()
            default = tuple(float(v) for v in given) or (md["fill"],) * len(names)
            out.append(SettingInfo(f.name, "float", default, unit, doc, sym, tuple(names)))
            continue
        default = f.default if f.default is not dataclasses.MISSING else (
            f.default_factory() if f.default_factory is not dataclasses.MISSING else None)
        if isinstance(default, tuple):
            out.append(SettingInfo(f.name, "float", tuple(float(v) for v in default), unit, doc,
                                   sym, tuple(str(i) for i in range(len(default)))))
        elif default is None or isinstance(default, (bool, int, float, str)):
            out.append(SettingInfo(f.name, _KINDS.get(type(default), "float"), default, unit, doc,
                                   sym))
    return out


def build(cls, values: dict, plant, path: str = "controller"):
    """The dataclass ``cls`` from ``values`` (setting name → value), every key and value checked:
    an unknown key names the allowed ones, a value of the wrong type or length says what is
    allowed, and the dataclass's own checks (``__post_init__``) keep their messages."""
    infos = {s.name: s for s in describe(cls, plant)}
    kw = {}
    for k, v in values.items():
        if k not in infos:
            near = close_key(k, infos)
            hint = f"; did you mean '{path}.{near[0]}'?" if near else ""
            raise ConfigError(f"{path}.{k} = {v!r}: unknown setting{hint} (the settings of this "
                              f"controller: {', '.join(infos) or 'none'})")
        s = infos[k]
        where = f"{path}.{k}"
        kw[k] = _vector(where, v, s) if s.is_vector else _scalar(where, v, s.kind)
    try:
        return cls(**kw)
    except DipcError as exc:
        msg = str(exc)
        raise ConfigError(msg if msg.startswith(path + ".") else f"{path}.{msg}") from None


def _scalar(where, v, kind):
    if kind in _TYPED:
        types, rule = _TYPED[kind]
        if not isinstance(v, types):
            raise field_error(ConfigError, where, v, rule)
        return bool(v) if kind == "bool" else v
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise field_error(ConfigError, where, v, "an integer" if kind == "int" else "a number")
    if kind == "int":
        if float(v) != int(v):
            raise field_error(ConfigError, where, v, "an integer")
        return int(v)
    if math.isnan(float(v)):
        raise field_error(ConfigError, where, v, "a number (not NaN)")
    return float(v)


def _vector(where, v, s: SettingInfo) -> tuple:
    n = len(s.components)
    if isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool):
        v = [v] * n
    if not isinstance(v, (list, tuple, np.ndarray)) or len(v) != n:
        raise field_error(ConfigError, where, v, f"{n} numbers, one per entry "
                          f"({', '.join(s.components)}), or one number for all")
    return tuple(_scalar(f"{where}[{i}]", x, "float") for i, x in enumerate(v))


def values_of(obj) -> dict:
    """A settings dataclass as a plain dict (vectors as lists: what a TOML file holds)."""
    values = {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}
    return {k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}


def filled(obj, plant) -> dict:
    """Every setting with its value, vectors filled from their declaration (the factory's
    keyword arguments)."""
    vectors = {s.name: s.default for s in describe(type(obj), plant) if s.is_vector}
    values = {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}
    return {k: vectors[k] if v is None and k in vectors else v for k, v in values.items()}


__all__ = ["per_state", "per_input", "setting", "SettingInfo", "describe", "build", "values_of",
           "filled"]
