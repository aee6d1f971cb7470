"""The plant registry's built-in plants: ``dipc`` (the paper's), ``pendubot``, ``triple``.

``dipc.plant(name)`` returns one; ``dipc.plants()`` lists them. The DIPC runs on the hand-tuned
kernels of :mod:`dipc._physics`; the others on kernels generated from one planar-chain
description (:mod:`dipc.plants.chain`, ``python -m dipc.plants.generate``).
"""

from __future__ import annotations

import math

from ..core.plant import Plant
from ..core.registry import register_plant
from ..core.spaces import Space

HALF_PI = 0.5 * math.pi
#: success tolerances of every built-in plant: within 0.01 (m, rad) of the target, rates below 0.05
TOL_POS, TOL_RATE = 0.01, 0.05


def _dipc() -> Plant:
    from ..model import STATE_NAMES, STATE_UNITS, UPRIGHT
    from ..params import PAPER, PARAM_FIELDS, PRESETS, Params

    state = Space(STATE_NAMES, STATE_UNITS, ("x", "ẋ", "θ1", "θ̇1", "θ2", "θ̇2"),
                  (False, False, True, False, True, False), tuple(float(v) for v in UPRIGHT),
                  (TOL_POS, TOL_RATE) * 3)
    inputs = Space(("u1", "u2"), ("N", "N·m"))
    return Plant("dipc", "dipc.plants._dipc_kernels", state, inputs, PARAM_FIELDS, PAPER,
                 PRESETS, Params, actuated=(0, 2), limits={"rail": 0, "joint1": 2},
                 description="cart (force u1) + link 1 (torque u2) + passive link 2 (Albahkali, eq. (1)-(4))")


register_plant("dipc", _dipc)
