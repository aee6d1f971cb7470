"""The controller contract.

A controller is any object with ``reset()``, ``__call__(t, measurement) -> inputs``, its
``settings`` (a dataclass or dict), ``mode_names`` and ``compiled()``. ``compiled()`` returns
``None`` (the Python engine only) or a :class:`CompiledController`: the kernels and arrays with
which :mod:`dipc.loop` runs it inside the one compiled closed loop.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np


@dataclass(frozen=True, eq=False)
class CompiledController:
    """What a controller hands the compiled closed loop.

    ``prepare(cfg) -> ctx``, ``reset(ctx, mem)`` and ``step(ctx, mem, t, y, u)`` are numba
    kernels defined at the top level of an importable module (the loop imports them by name).
    ``config`` is the one packed configuration array, ``memory`` the controller's state array
    (its length is the memory size; the loop mutates it), ``mode_slot`` the memory slot holding
    the mode code (−1: one mode), ``catch_mode`` the mode code that counts as caught (balance;
    −1: none), ``metrics`` the memory slots reported as metrics at the end of a run, by name,
    ``stop_slot`` a memory slot the controller sets non-zero to end the run (−1: never),
    ``full`` the step with every law of the controller compiled in, where ``step`` is a variant
    with some pruned for this configuration (None: ``step`` is the full one); a batch whose
    rows' steps differ runs :meth:`full_step` (:func:`common_kernels`).
    """

    prepare: object
    reset: object
    step: object
    config: np.ndarray
    memory: np.ndarray
    mode_slot: int = -1
    catch_mode: int = -1
    metrics: dict = field(default_factory=dict)
    stop_slot: int = -1
    full: object = None

    @property
    def memory_size(self) -> int:
        return int(self.memory.shape[0])

    @property
    def full_step(self):
        return self.step if self.full is None else self.full

    def metric_slots(self) -> np.ndarray:
        return np.array(list(self.metrics.values()), dtype=np.int64)


def common_kernels(kernels):
    """The kernels that run every one of ``kernels`` (a batch's rows): the first when all share
    its step, else the first with its full step when all share that; None when they differ."""
    first = kernels[0]
    if all(k.step is first.step for k in kernels):
        return first
    if all(k.full_step is first.full_step for k in kernels):
        return replace(first, step=first.full_step, full=None)
    return None
