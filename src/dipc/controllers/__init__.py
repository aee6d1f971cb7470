"""The controller registry's built-in controllers.

``albahkali`` — the paper's impulse–momentum supervisor (DIPC; :class:`dipc.SwingUpController`);
``lqr`` — a generic LQR about any equilibrium of any plant (:class:`~dipc.controllers.lqr.LQR`).
``dipc.core.registry.controller(name, plant, **settings)`` builds one; each has ``compiled()``,
so the one closed loop of :mod:`dipc.loop` runs it (``simulate``, ``simulate_many``).
"""

from __future__ import annotations

from ..core.registry import register_controller


def _albahkali(plant, params=None, **settings):
    from ..control import SwingUpConfig, SwingUpController
    from ..errors import ConfigError, field_error

    if plant.name != "dipc":
        raise field_error(ConfigError, "controller", "albahkali", "used on the 'dipc' plant (the paper's method)")
    rate = settings.pop("control_rate", 1000.0)
    return SwingUpController(plant.params if params is None else params, SwingUpConfig(**settings),
                             control_rate=rate)


def _lqr(plant, params=None, **settings):
    from .lqr import LQR

    return LQR(plant, params=params, **settings)


register_controller("albahkali", _albahkali)
register_controller("lqr", _lqr)
