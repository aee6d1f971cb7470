"""The Python face shared by the one-mode swing-up pumps (``energy``'s and ``fantoni``'s): a
compiled law (``prepare``, ``reset``, ``step``, ``law`` of the controller's module) over a
configuration row, called sample by sample or handed to the compiled loop."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .._util.jit import njit
from .._util.scalar import FAST
from ..core.controller import CompiledController
from ..core.layout import Layout

#: a pump's memory: the mode code (0 = pump) and the last value of its Lyapunov function
MEMORY = Layout(("mode", 1), ("lyapunov", 1))
M_MODE = MEMORY.offset("mode")
M_LYAP = MEMORY.offset("lyapunov")
PUMP = 0


@njit(**FAST)
def reset(mem, p, g, e):
    """A pump's memory at the start: pumping, no Lyapunov value yet (``p`` its plant's
    parameters, ``g`` its gains, ``e`` its energy target: the views of its ``prepare``)."""
    mem[M_MODE] = PUMP
    mem[M_LYAP] = math.nan


class PumpKernels(NamedTuple):
    """A pump's compiled kernels (its memory is :data:`MEMORY`, its reset :func:`reset`) and
    the names of its gains (in the configuration's order)."""

    prepare: object
    step: object
    law: object
    gains: tuple


class CompiledPump:
    """One mode, ``pump``; a subclass sets :attr:`kernels`, the ``settings`` type name and
    its energy target's name, and after ``CompiledPump.__init__(plant, params)`` (the plant and
    the model's parameters, default the plant's) calls :meth:`_build` with its configuration
    row, gains and energy target. ``law(measured)`` gives the law's quantities at a state (the
    controller module's docstring names them)."""

    mode_names = ("pump",)
    mode_code = PUMP
    kernels: PumpKernels
    settings_type: str
    energy_name: str

    def __init__(self, plant, params=None):
        self.plant = plant
        self.params = plant.params if params is None else params

    def _build(self, config: np.ndarray, gains: tuple, energy: float) -> None:
        self.gains, self.config = gains, config
        setattr(self, self.energy_name, energy)
        self.memory = np.zeros(MEMORY.size)
        self._ctx = self.kernels.prepare(self.config)
        self.reset()

    def reset(self) -> None:
        reset(self.memory, *self._ctx)

    def __call__(self, t, measured):
        return self.kernels.step(float(t), tuple(float(v) for v in measured), self.memory,
                                 *self._ctx)

    def law(self, measured):
        return self.kernels.law(*self._ctx, tuple(float(v) for v in measured))

    def settings(self) -> dict:
        return {"type": self.settings_type,
                **dict(zip(self.kernels.gains, self.gains, strict=True)),
                self.energy_name: getattr(self, self.energy_name)}

    def compiled(self) -> CompiledController:
        k = self.kernels
        return CompiledController(k.prepare, reset, k.step, self.config, self.memory,
                                  mode_slot=M_MODE, catch_mode=-1, metrics={"lyapunov_end": M_LYAP})
