"""The Python face shared by the one-mode swing-up pumps (``energy``'s and ``fantoni``'s): a
compiled law (``prepare``, ``reset``, ``step``, ``law`` of the controller's module) over a
configuration row, called sample by sample or handed to the compiled loop."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .._jit import njit
from .._physics import FAST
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
    """A pump's compiled kernels and its memory layout (slots of the mode and of the
    Lyapunov function) and the names of its gains (in the configuration's order)."""

    prepare: object
    reset: object
    step: object
    law: object
    memory_size: int
    mode_slot: int
    lyapunov_slot: int
    gains: tuple


class CompiledPump:
    """One mode, ``pump``; a subclass sets :attr:`kernels`, ``mode_code``, the ``settings``
    type name and its energy target's name, and calls :meth:`_build` with its configuration
    row, gains and energy target. ``law(measured)`` gives the law's quantities at a state
    (the controller module's docstring names them)."""

    mode_names = ("pump",)
    kernels: PumpKernels
    settings_type: str
    energy_name: str

    def _build(self, config: np.ndarray, gains: tuple, energy: float) -> None:
        self.gains, self.config = gains, config
        setattr(self, self.energy_name, energy)
        self.memory = np.zeros(self.kernels.memory_size)
        self._ctx = self.kernels.prepare(self.config)
        self.reset()

    def reset(self) -> None:
        self.kernels.reset(self.memory, *self._ctx)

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
        return CompiledController(k.prepare, k.reset, k.step, self.config, self.memory,
                                  mode_slot=k.mode_slot, catch_mode=-1,
                                  metrics={"lyapunov_end": k.lyapunov_slot})
