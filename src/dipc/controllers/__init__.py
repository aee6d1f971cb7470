"""The controller registry's built-in controllers.

``albahkali`` — the paper's impulse–momentum supervisor (DIPC; :class:`dipc.SwingUpController`);
``lqr`` — a generic LQR about any equilibrium of any plant (:class:`~dipc.controllers.lqr.LQR`);
``energy`` — an energy-based swing-up on collocated partial feedback linearization, then the
LQR catch (:mod:`~dipc.controllers.energy`); ``fantoni`` — the pendubot's energy-based
swing-up of Fantoni, Lozano & Spong (2000), then the LQR catch (:mod:`~dipc.controllers.fantoni`);
``trajopt`` — a swing-up planned by direct collocation (CasADi, IPOPT), tracked by a TVLQR,
then the LQR (:mod:`~dipc.controllers.trajopt`); ``impulse`` — the paper's method for any chain
whose last joint is passive (pendubot, DIPC, triple), then the LQR catch
(:mod:`~dipc.controllers.impulse`); ``hybrid`` — ``trajopt``, handing over to ``impulse`` when
the state leaves the plan's reach (:mod:`~dipc.controllers.hybrid`);
``constant`` — the same inputs every sample; ``switch`` — a swing-up controller, then a catch
controller on its cost-to-go (:class:`~dipc.controllers.switch.Switch`).
``dipc.core.registry.controller(name, plant, **settings)`` builds one; each has ``compiled()``,
so the one closed loop of :mod:`dipc.loop` runs it (``simulate``, ``simulate_many``).
"""

from __future__ import annotations

import importlib

from ..core.registry import register_controller


def _albahkali(plant, params=None, control_rate=1000.0, **settings):
    from ..control import SwingUpConfig, SwingUpController
    from ..errors import ConfigError, field_error

    if plant.name != "dipc":
        raise field_error(ConfigError, "controller", "albahkali", "used on the 'dipc' plant (the paper's method)")
    return SwingUpController(plant.params if params is None else params, SwingUpConfig(**settings),
                             control_rate=control_rate)


def _lqr(plant, params=None, control_rate=1000.0, discrete=True, **settings):
    from .lqr import LQR

    return LQR(plant, params=params, control_rate=control_rate if discrete else None, **settings)


def _switch(plant, params=None, swing="constant", catch="lqr", enter=1.0, leave=None,
            control_rate=1000.0, swing_settings=None, catch_settings=None):
    from ..core.registry import controller
    from .switch import Switch

    def make(c, s):
        if not isinstance(c, str):
            return c
        return controller(c, plant, params=params, control_rate=control_rate, **(s or {}))

    return Switch(make(swing, swing_settings), make(catch, catch_settings), enter, leave)


def _made_by(module: str, name: str = "make"):
    """The factory ``module.name(plant, params=params, **settings)``, imported on first use."""
    def factory(plant, params=None, **settings):
        return getattr(importlib.import_module(module, __name__), name)(plant, params=params,
                                                                         **settings)
    return factory


def _class(module: str, name: str):
    """A function returning the class ``module.name``, imported on first call."""
    return lambda: getattr(importlib.import_module(module, __name__), name)


# settings classes are named by a function, so that a registry lookup imports nothing heavy
register_controller("albahkali", _albahkali, settings=_class("..control", "SwingUpConfig"),
                    plants=("dipc",))
register_controller("energy", _made_by(".energy"), settings=_class(".energy", "EnergySettings"),
                    plants=("dipc",))
register_controller("fantoni", _made_by(".fantoni"), settings=_class(".fantoni", "FantoniSettings"),
                    plants=("pendubot",))
# trajopt: made for the DIPC (its first plant: a DIPC swing-up of the benchmark), also the pendubot's
register_controller("trajopt", _made_by(".trajopt"), settings=_class(".trajopt", "TrajoptSettings"),
                    plants=("dipc", "pendubot"))
register_controller("constant", _made_by(".basic", "Constant"), settings=_class(".basic", "ConstantSettings"))
register_controller("switch", _switch)
register_controller("lqr", _lqr, settings=_class(".lqr", "LQRSettings"))
register_controller("impulse", _made_by(".impulse"), settings=_class(".impulse", "ImpulseSettings"),
                    plants=("pendubot", "dipc", "triple"))
register_controller("hybrid", _made_by(".hybrid"), settings=_class(".hybrid", "HybridSettings"),
                    plants=("pendubot",))
