"""Registries: plants and controllers by name.

The built-ins register themselves when ``dipc`` is imported (``dipc.plants``,
``dipc.controllers``): the registry imports no plant and no controller.
"""

from __future__ import annotations

import difflib

from ..errors import ConfigError, field_error

_PLANTS: dict[str, object] = {}
_PLANT_FACTORIES: dict[str, object] = {}
_CONTROLLERS: dict[str, object] = {}


def _unknown(kind: str, name, known) -> ConfigError:
    near = difflib.get_close_matches(str(name), sorted(known), 1)
    hint = f" (did you mean {near[0]!r}?)" if near else ""
    return field_error(ConfigError, kind, name, "one of " + ", ".join(sorted(known)) + hint)


def register_plant(name: str, factory) -> None:
    """Register ``factory() -> Plant`` under ``name`` (built on first use)."""
    _PLANT_FACTORIES[name] = factory
    _PLANTS.pop(name, None)


def plant(name: str = "dipc"):
    """The registered plant called ``name`` (``"dipc"``, ``"pendubot"``, ``"triple"``, …)."""
    if name not in _PLANT_FACTORIES:
        raise _unknown("plant", name, _PLANT_FACTORIES)
    p = _PLANTS.get(name)
    if p is None:
        p = _PLANTS[name] = _PLANT_FACTORIES[name]()
    return p


def plants() -> tuple[str, ...]:
    """The names of the registered plants."""
    return tuple(sorted(_PLANT_FACTORIES))


def register_controller(name: str, factory) -> None:
    """Register ``factory(plant, params=None, **settings) -> controller`` under ``name``."""
    _CONTROLLERS[name] = factory


def controller(name: str, plant_=None, params=None, **settings):
    """A controller of the registry for a plant (default: the DIPC)."""
    if name not in _CONTROLLERS:
        raise _unknown("controller", name, _CONTROLLERS)
    pl = plant("dipc") if plant_ is None else (plant(plant_) if isinstance(plant_, str) else plant_)
    return _CONTROLLERS[name](pl, params=params, **settings)


def controllers() -> tuple[str, ...]:
    return tuple(sorted(_CONTROLLERS))
