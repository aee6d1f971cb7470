"""Basic controllers for any plant: a constant input (``(0, …)`` is the passive plant)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._jit import njit
from .._util.scalar import FAST
from ..core.controller import CompiledController
from ..core.settings import per_input


@dataclass(frozen=True)
class ConstantSettings:
    """The settings of the registry's ``constant``: the inputs held at every sample."""

    u: tuple | None = per_input(0.0, doc="the inputs held at every sample (zeros: passive)")


@njit(**FAST)
def prepare(c):
    return (c,)


@njit(**FAST)
def reset(mem, c):
    mem[0] = 0.0


@njit(**FAST)
def step_1(t, y, mem, c):
    return (c[0],)


@njit(**FAST)
def step_2(t, y, mem, c):
    return (c[0], c[1])


@njit(**FAST)
def step_3(t, y, mem, c):
    return (c[0], c[1], c[2])


_STEPS = {1: step_1, 2: step_2, 3: step_3}


class Constant:
    """The same inputs ``u`` (one per plant input; default zeros) at every sample."""

    mode_names = ("open_loop",)
    mode_code = 0

    def __init__(self, plant, params=None, u=None, control_rate=None):
        self.plant = plant
        m = plant.n_input
        self.u = np.zeros(m) if u is None else np.broadcast_to(np.asarray(u, dtype=float), (m,)).copy()
        self.memory = np.zeros(1)

    def reset(self) -> None:
        pass

    def __call__(self, t, measured):
        return tuple(self.u)

    def settings(self) -> dict:
        return {"type": "constant", "u": self.u.tolist()}

    def compiled(self) -> CompiledController:
        return CompiledController(prepare, reset, _STEPS[self.plant.n_input], self.u.copy(),
                                  self.memory)
