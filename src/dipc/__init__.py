"""dipc — impulse–momentum swing-up and LQR balance of a double inverted pendulum on a cart.

A reference implementation of T. A. Albahkali, "An Impulse-Momentum Approach to Swing-Up Control
of Double Inverted Pendulum on a Cart": the plant of eq. (1)–(4) (with the corrections of the
errata), the Case I / Case II control laws of Sec. IV, the algorithm of Sec. V as a state
machine, a sampled-data simulator and the reproduction of Sec. VI.

State ``(x, ẋ, θ1, θ̇1, θ2, θ̇2)``: cart position [m] and velocity [m/s], link 1 from the horizontal
(counter-clockwise, upright π/2) [rad], link 2 relative to link 1 (upright 0) [rad], and rates.
Inputs ``(u1, u2)``: cart force [N], joint-1 torque [N·m].
"""

from __future__ import annotations

# _moved first: the old import paths of moved modules (dipc/_moved.py); plants: the package
# (calling it lists the plant registry)
from . import _moved, plants
from ._version import __version__  # noqa: E402, F401  (dipc.__version__)
from .analysis import metrics  # noqa: E402
from .controllers.albahkali import control  # noqa: E402
from .controllers.albahkali.control import (  # noqa: E402
    LQRController,
    SwingUpConfig,
    SwingUpController,
    lqr_design,
)
from .core.registry import controller, controllers, plant  # noqa: E402
from .errors import ConfigError, DipcError, ParameterError, SimulationError, StateError  # noqa: E402
from .plants.dipc import export, model, params  # noqa: E402
from .plants.dipc.params import PAPER, PAPER_START, Params  # noqa: E402
from .scenario import Scenario, default_scenario, load_scenario  # noqa: E402
from .sim import SimConfig, simulate, simulate_ivp  # noqa: E402
from .sim.batch import simulate_many  # noqa: E402
from .sim.realtime import RealtimeController  # noqa: E402
from .sim.runs import RunSettings, simulate_many_plant, simulate_plant  # noqa: E402
from .sim.trajectory import Event, Trajectory  # noqa: E402

__all__ = [
    "PAPER", "PAPER_START", "Params", "SwingUpConfig", "SwingUpController", "LQRController",
    "lqr_design", "SimConfig", "simulate", "simulate_many", "simulate_ivp", "Trajectory", "Event",
    "DipcError", "ParameterError", "StateError", "ConfigError", "SimulationError",
    "RealtimeController", "plant", "plants", "simulate_plant", "simulate_many_plant", "RunSettings", "controller", "controllers", "model", "control", "metrics", "params", "export", "Scenario", "default_scenario", "load_scenario",
]

__getattr__ = _moved.package_getattr(__name__)  # dipc.batch, from dipc import plot, …
