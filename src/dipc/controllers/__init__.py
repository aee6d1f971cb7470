"""The controller registry's built-in controllers.

``albahkali`` — the paper's impulse–momentum supervisor (DIPC; :class:`dipc.SwingUpController`);
``lqr`` — a generic LQR about any equilibrium of any plant (:class:`~dipc.controllers.lqr.LQR`);
``energy`` — an energy-based swing-up on collocated partial feedback linearization, then the
LQR catch (:mod:`~dipc.controllers.energy`); ``fantoni`` — the pendubot's energy-based
swing-up of Fantoni, Lozano & Spong (2000), then the LQR catch (:mod:`~dipc.controllers.fantoni`);
``trajopt`` — a swing-up planned by direct
collocation (CasADi, IPOPT), tracked by a TVLQR, then the LQR (:mod:`~dipc.controllers.trajopt`);
``impulse`` — the paper's method for any chain whose last joint is passive (pendubot, DIPC,
triple), then the LQR catch (:mod:`~dipc.controllers.impulse`);
``hybrid`` — ``trajopt``, handing over to ``impulse`` when the state leaves the plan's
reach (:mod:`~dipc.controllers.hybrid`);
``constant`` — the same inputs every sample; ``switch`` — a swing-up controller, then a catch
controller on its cost-to-go (:class:`~dipc.controllers.switch.Switch`).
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


def _lqr(plant, params=None, control_rate=1000.0, discrete=True, **settings):
    from .lqr import LQR

    return LQR(plant, params=params, control_rate=control_rate if discrete else None, **settings)


def _constant(plant, params=None, **settings):
    from .basic import Constant

    return Constant(plant, params=params, **settings)


def _switch(plant, params=None, swing="constant", catch="lqr", enter=1.0, leave=None,
            control_rate=1000.0, swing_settings=None, catch_settings=None):
    from ..core.registry import controller
    from .switch import Switch

    def make(c, s):
        if not isinstance(c, str):
            return c
        return controller(c, plant, params=params, control_rate=control_rate, **(s or {}))

    return Switch(make(swing, swing_settings), make(catch, catch_settings), enter, leave)


def _energy(plant, params=None, **settings):
    from .energy import make

    return make(plant, params=params, **settings)


def _energy_settings():
    from .energy import EnergySettings

    return EnergySettings


def _fantoni(plant, params=None, **settings):
    from .fantoni import make

    return make(plant, params=params, **settings)


def _fantoni_settings():
    from .fantoni import FantoniSettings

    return FantoniSettings


def _trajopt(plant, params=None, **settings):
    from .trajopt import make

    return make(plant, params=params, **settings)


def _trajopt_settings():
    from .trajopt import TrajoptSettings

    return TrajoptSettings


def _swingup_config():
    from ..control import SwingUpConfig

    return SwingUpConfig


def _constant_settings():
    from .basic import ConstantSettings

    return ConstantSettings


def _lqr_settings():
    from .lqr import LQRSettings

    return LQRSettings


# settings classes are named by a function, so that a registry lookup imports nothing heavy
register_controller("albahkali", _albahkali, settings=_swingup_config, plants=("dipc",))
register_controller("energy", _energy, settings=_energy_settings, plants=("dipc",))
register_controller("fantoni", _fantoni, settings=_fantoni_settings, plants=("pendubot",))
# trajopt: made for the DIPC (its first plant: a DIPC swing-up of the benchmark), also the pendubot's
register_controller("trajopt", _trajopt, settings=_trajopt_settings, plants=("dipc", "pendubot"))
register_controller("constant", _constant, settings=_constant_settings)
register_controller("switch", _switch)
register_controller("lqr", _lqr, settings=_lqr_settings)


def _impulse(plant, params=None, **settings):
    from .impulse import make

    return make(plant, params=params, **settings)


def _impulse_settings():
    from .impulse import ImpulseSettings

    return ImpulseSettings


register_controller("impulse", _impulse, settings=_impulse_settings,
                    plants=("pendubot", "dipc", "triple"))


def _hybrid(plant, params=None, **settings):
    from .hybrid import make

    return make(plant, params=params, **settings)


def _hybrid_settings():
    from .hybrid import HybridSettings

    return HybridSettings


register_controller("hybrid", _hybrid, settings=_hybrid_settings, plants=("pendubot",))
