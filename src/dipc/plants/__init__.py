"""The plant registry's built-in plants: ``dipc`` (the paper's), ``double_pendulum`` (DFKI's
two-link arm, both joints driven) and its actuation variants ``pendubot`` and ``acrobot``,
``triple``.

``dipc.plant(name)`` returns one; ``dipc.plants()`` lists them. The DIPC runs on the hand-tuned
kernels of :mod:`dipc._physics`; the others on kernels generated from one planar-chain
description (:mod:`dipc.plants.chain`, ``python -m dipc.plants.generate``).
"""

from __future__ import annotations

import functools
import math
import sys

from ..core.params import PlantParams
from ..core.plant import Plant
from ..core.registry import plants as registered_plants
from ..core.registry import register_plant
from ..core.spaces import Space
from .chain import DIPC, load_presets, shipped
from .dipc.params import PAPER, PAPER_START, PARAM_FIELDS, PRESETS, Params

#: success tolerances of every built-in plant: within 0.01 (m, rad) of the target, rates below 0.05
TOL_POS, TOL_RATE = 0.01, 0.05


def _state_space(ch) -> Space:
    """A chain's state space: x, θi and their rates, angles θ1 … θn, upright, the tolerances."""
    syms = tuple(n.replace("th", "θ").replace("xd", "ẋ") if not n.endswith("d") or n == "xd"
                 else "θ̇" + n[2:-1] for n in ch.state_names)
    units = tuple(("rad" if n.startswith("th") else "m") + ("/s" if n.endswith("d") else "")
                  for n in ch.state_names)
    tol = tuple(TOL_RATE if n.endswith("d") else TOL_POS for n in ch.state_names)
    return Space(ch.state_names, units, syms, ch.angle_mask, ch.upright, tol)


def _chain_plant(name: str, inputs: Space, limits: dict, description: str) -> Plant:
    """A plant generated from its chain description (kernels in plants/generated/)."""
    ch = shipped(name)
    make = functools.partial(PlantParams, ch.param_fields, ch.param_units)
    presets = {k: make(**v) for k, v in load_presets(name).items()}
    actuated = tuple(ch.state_names.index(q) for q in ch.input_coordinates)
    hanging = list(ch.upright)   # every link hanging at rest: θ1 = −π/2, the rest straight on it
    hanging[ch.state_names.index("th1")] = -0.5 * math.pi
    return Plant(name, f"dipc.plants.generated.{name}", _state_space(ch), inputs, ch.param_fields,
                 presets["default"], presets, make, actuated=actuated, limits=limits,
                 description=description, start=hanging)


register_plant("dipc", functools.partial(
    Plant, "dipc", "dipc.plants.dipc.kernels", _state_space(DIPC),
    Space(("u1", "u2"), ("N", "N·m")), PARAM_FIELDS, PAPER, PRESETS, Params,
    actuated=(0, 2), limits={"rail": 0, "joint1": 2},
    description="cart (force u1) + link 1 (torque u2) + passive link 2 (Albahkali, eq. (1)-(4))",
    start=PAPER_START))
for _name, _inputs, _limits, _description in (
        ("double_pendulum", Space(("u1", "u2"), ("N·m", "N·m"), ("τ1", "τ2")), {"joint1": 0},
         "fixed base, torques at joints 1 and 2 (DFKI's double_pendulum; rotors and joint friction)"),
        ("pendubot", Space(("u1",), ("N·m",), ("τ1",)), {"joint1": 0},
         "double_pendulum with joint 2 passive (dfki double_pendulum design C.1)"),
        ("acrobot", Space(("u1",), ("N·m",), ("τ2",)), {"joint1": 0},
         "double_pendulum with joint 1 passive, torque at joint 2"),
        ("triple", Space(("u1", "u2", "u3"), ("N", "N·m", "N·m")), {"rail": 0, "joint1": 2},
         "cart (force u1) + link 1 (torque u2) + link 2 (torque u3) + passive link 3")):
    register_plant(_name, functools.partial(_chain_plant, _name, _inputs, _limits, _description))
del _name, _inputs, _limits, _description   # the loop's names are not the package's


class _PlantsModule(type(math)):
    """``dipc.plants()`` lists the registry while ``dipc.plants`` stays this package (its
    submodules ``chain``, ``generate``, ``generated`` are reached as usual)."""

    def __call__(self) -> tuple[str, ...]:
        return registered_plants()


sys.modules[__name__].__class__ = _PlantsModule
