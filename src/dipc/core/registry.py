"""Registries: plants and controllers by name.

The built-ins register themselves when ``dipc`` is imported (``dipc.plants``,
``dipc.controllers``): the registry imports no plant and no controller.
"""

from __future__ import annotations

import dataclasses

from .._util.values import close_key
from ..errors import ConfigError, field_error

_PLANTS: dict[str, object] = {}
_PLANT_FACTORIES: dict[str, object] = {}
_CONTROLLERS: dict[str, object] = {}
_SETTINGS: dict[str, object] = {}
_CONTROLLER_PLANTS: dict[str, tuple | None] = {}


def _known(kind: str, name, known) -> None:
    """Refuse a name the registry ``known`` does not hold, naming the closest it does."""
    if name in known:
        return
    near = close_key(str(name), sorted(known))
    hint = f" (did you mean {near[0]!r}?)" if near else ""
    raise field_error(ConfigError, kind, name, "one of " + ", ".join(sorted(known)) + hint)


def register_plant(name: str, factory) -> None:
    """Register ``factory() -> Plant`` under ``name`` (built on first use)."""
    _PLANT_FACTORIES[name] = factory
    _PLANTS.pop(name, None)


def plant(name: str = "dipc"):
    """The registered plant called ``name`` (``"dipc"``, ``"pendubot"``, ``"triple"``, …)."""
    _known("plant", name, _PLANT_FACTORIES)
    if name not in _PLANTS:
        _PLANTS[name] = _PLANT_FACTORIES[name]()
    return _PLANTS[name]


def plants() -> tuple[str, ...]:
    """The names of the registered plants."""
    return tuple(sorted(_PLANT_FACTORIES))


def register_controller(name: str, factory, settings=None, plants=None) -> None:
    """Register ``factory(plant, params=None, control_rate=…, **settings) -> controller`` under
    ``name``. ``settings`` is the dataclass that declares its settings, or a function returning
    it (:mod:`dipc.core.settings`: scenarios, the CLI and study axes read it); ``plants`` the
    names of the plants it serves (None: any)."""
    _CONTROLLERS[name] = factory
    _SETTINGS[name] = settings
    _CONTROLLER_PLANTS[name] = None if plants is None else tuple(plants)


def controller_settings(name: str):
    """The settings dataclass a registered controller declared (None: it declared none). A
    registration may name the class by a function returning it (imported on first use)."""
    _known("controller", name, _CONTROLLERS)
    s = _SETTINGS.get(name)
    if s is not None and not (isinstance(s, type) and dataclasses.is_dataclass(s)):
        s = _SETTINGS[name] = s()
    return s


def check_pair(plant_name: str, controller_name: str) -> None:
    """Refuse a controller on a plant it does not serve, naming the plants it does."""
    serves = controller_plants(controller_name)
    if serves is not None and plant_name not in serves:
        raise field_error(ConfigError, "controller", controller_name,
                          f"used on {' or '.join(repr(p) for p in serves)} (not on {plant_name!r})")


def controller_plants(name: str) -> tuple | None:
    """The plants a registered controller serves, as its registration named them (None: any)."""
    _known("controller", name, _CONTROLLERS)
    return _CONTROLLER_PLANTS.get(name)


def controller(name: str, plant_=None, params=None, **settings):
    """A controller of the registry for a plant (default: the DIPC)."""
    _known("controller", name, _CONTROLLERS)
    pl = plant("dipc") if plant_ is None else (plant(plant_) if isinstance(plant_, str) else plant_)
    return _CONTROLLERS[name](pl, params=params, **settings)


def controllers() -> tuple[str, ...]:
    return tuple(sorted(_CONTROLLERS))
