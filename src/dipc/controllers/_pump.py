"""The Python face of a controller run by its compiled kernels (:class:`KernelFace`: ``trajopt``,
``impulse``'s swing-up, the pumps) and the one-mode swing-up pumps' (:class:`CompiledPump`:
``energy``'s and ``fantoni``'s), called sample by sample or handed to the compiled loop."""

from __future__ import annotations

import math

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


class KernelFace:
    """A controller whose Python call runs its compiled kernels on its own ``memory``: after
    :meth:`_bind`, ``reset()`` and ``__call__`` are the kernels' reset and step over the views
    ``prepare(config)`` gives, the mode code is ``memory[mode_slot]`` and :meth:`compiled` hands
    the same kernels and arrays to the compiled loop (``catch_mode``, ``metrics``: its
    :class:`~dipc.core.controller.CompiledController`'s)."""

    def _bind(self, kernels: tuple, config: np.ndarray, memory_size: int, mode_slot: int,
              catch_mode: int = -1, metrics: dict | None = None) -> None:
        self._compiled = CompiledController(*kernels, config, np.zeros(memory_size),
                                            mode_slot=mode_slot, catch_mode=catch_mode,
                                            metrics=metrics or {})
        self._ctx = kernels[0](config)
        self.reset()

    @property
    def config(self) -> np.ndarray:
        """The configuration row (the compiled form's, the same array)."""
        return self._compiled.config

    @property
    def memory(self) -> np.ndarray:
        """The controller's memory (the compiled form's, the same array)."""
        return self._compiled.memory

    @property
    def mode_code(self) -> int:
        c = self._compiled
        return int(c.memory[c.mode_slot])

    def reset(self) -> None:
        self._compiled.reset(self._compiled.memory, *self._ctx)

    def __call__(self, t, measured):
        c = self._compiled
        return c.step(float(t), tuple(float(v) for v in measured), c.memory, *self._ctx)

    def compiled(self) -> CompiledController:
        return self._compiled


class CompiledPump(KernelFace):
    """One mode, ``pump``: a subclass sets :attr:`kernels` (``prepare``, ``step``, ``law`` of its
    module), :attr:`gain_names` (its settings' gains in the configuration's order), its
    :attr:`settings_class`, the ``settings`` type name and its energy target's name. Made of the
    plant, the model's parameters (default the plant's) and the settings (default the class's),
    checked by :meth:`_check`; the configuration row is [params, gains, energy target], the
    target the plant's energy at its target state. ``law(measured)`` gives the law's quantities
    at a state (the controller module's docstring names them)."""

    mode_names = ("pump",)
    kernels: tuple
    gain_names: tuple
    settings_class: type
    settings_type: str
    energy_name: str

    def __init__(self, plant, params=None, settings=None):
        self.plant = plant
        self.params = plant.params if params is None else params
        s = self.settings_ = self.settings_class() if settings is None else settings
        self._check(s)
        self.gains = tuple(float(getattr(s, k)) for k in self.gain_names)
        energy = float(sum(plant.energy(plant.state.target, self.params)))
        setattr(self, self.energy_name, energy)
        config = np.concatenate([plant.param_array(self.params), self.gains, [energy]])
        self._bind((self.kernels[0], reset, self.kernels[1]), config, MEMORY.size, M_MODE,
                   metrics={"lyapunov_end": M_LYAP})

    def _check(self, settings) -> None:
        """The subclass's checks of its settings on this plant (none here)."""

    def law(self, measured):
        return self.kernels[2](*self._ctx, tuple(float(v) for v in measured))

    def settings(self) -> dict:
        return {"type": self.settings_type, **dict(zip(self.gain_names, self.gains, strict=True)),
                self.energy_name: getattr(self, self.energy_name)}
