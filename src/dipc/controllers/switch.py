"""``Switch``: a swing-up controller, then a catch controller, switched on the catch's
cost-to-go — a controller like any other (Python call, settings, compiled kernels).

The switch enters the catch when V(e) = eᵀ·P·e of the catch controller (an LQR: its P, target
and angle flags) falls to ``enter`` and goes back to the swing-up (reset) when V rises above
``leave``. Its modes are the swing-up's, then ``balance``; every switch is in its memory
(count, time) and in the mode record.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from ..core.controller import CompiledController
from ..errors import ConfigError, field_error

_TEMPLATE = Path(__file__).with_name("_switch_template.py")


def _render(a: CompiledController, b: CompiledController):
    from .. import _render as loop

    lines = []
    for who, c in (("swing", a), ("catch", b)):
        for part in ("prepare", "reset", "step"):
            mod, name = loop.where(getattr(c, part), part)
            lines.append(f"from {mod} import {name} as {who}_{part}")
    na, nb = loop.ctx_arity(a), loop.ctx_arity(b)
    sa = ", ".join(f"a{i}" for i in range(na))
    sb = ", ".join(f"b{i}" for i in range(nb))
    # calls pass the items; signatures take them; a one-item tuple needs its comma
    text_repl = {"SWING_CTX, CATCH_CTX)": ", ".join(x for x in (sa, sb) if x) + ")",
                 "SWING_CTX)": sa + ")", "CATCH_CTX)": sb + ")"}
    srcs = [loop.where(getattr(c, p), p)[0] for c in (a, b) for p in ("prepare", "reset", "step")]
    tag = f"dipc_switch_{loop.where(a.step, 'step')[1]}_{loop.where(b.step, 'step')[1]}"
    name, text = loop.render(_TEMPLATE, lines, text_repl, tag, srcs, many=tuple(text_repl))
    return loop.load_rendered(name, text)


class Switch:
    """``catch`` must have ``P``, ``equilibrium`` and its plant (the generic
    :class:`~dipc.controllers.lqr.LQR` has); ``leave`` defaults to 10 × ``enter``."""

    def __init__(self, swing, catch, enter: float = 1.0, leave: float | None = None):
        for name in ("P", "equilibrium", "plant"):
            if not hasattr(catch, name):
                raise field_error(ConfigError, "catch", type(catch).__name__,
                                  f"a controller with a cost-to-go matrix (an LQR: no {name!r})")
        leave = 10.0 * enter if leave is None else leave
        if not (math.isfinite(enter) and enter > 0 and math.isfinite(leave) and leave >= enter):
            raise field_error(ConfigError, "enter/leave", (enter, leave), "finite levels 0 < enter ≤ leave")
        self.swing, self.catch = swing, catch
        self.enter, self.leave = float(enter), float(leave)
        self.plant = catch.plant
        names = tuple(getattr(swing, "mode_names", ("swing",)))
        self.mode_names = names + ("balance",)
        self._k = len(names)
        self.mode_code, self.t_switch, self.catches = -1, math.nan, 0

    # ---- Python engine ----------------------------------------------------------------------
    def reset(self) -> None:
        self.swing.reset()
        self.catch.reset()
        self.mode_code, self.t_switch, self.catches = -1, math.nan, 0

    def __call__(self, t, measured):
        v = self.catch.cost_to_go(measured)
        caught = self.mode_code == self._k
        if not caught and v <= self.enter:
            caught, self.t_switch = True, float(t)
            self.catches += 1
            self.catch.reset()
        elif caught and v > self.leave:
            caught, self.t_switch = False, float(t)
            self.swing.reset()
        if caught:
            self.mode_code = self._k
            return self.catch(t, measured)
        u = self.swing(t, measured)
        self.mode_code = int(getattr(self.swing, "mode_code", 0))
        return u

    def settings(self) -> dict:
        def s(c):
            return c.settings() if hasattr(c, "settings") else {"type": type(c).__name__}
        return {"type": "switch", "enter": self.enter, "leave": self.leave,
                "swing": s(self.swing), "catch": s(self.catch)}

    # ---- compiled -----------------------------------------------------------------------------
    def compiled(self):
        a, b = self.swing.compiled(), self.catch.compiled()
        if a is None or b is None:
            return None
        mod = _render(a, b)
        n = self.plant.n_state
        w = np.zeros(mod.N_W)
        w[mod.W_K], w[mod.W_ENTER], w[mod.W_LEAVE], w[mod.W_N] = self._k, self.enter, self.leave, n
        w[mod.W_SWING_MODE_SLOT] = a.mode_slot
        w[mod.W_NA_CFG], w[mod.W_NB_CFG] = a.config.shape[0], b.config.shape[0]
        w[mod.W_NA_MEM], w[mod.W_NB_MEM] = a.memory_size, b.memory_size
        cfg = np.concatenate([w, self.catch.equilibrium, np.array(self.plant.state.angles, float),
                              np.ravel(self.catch.P), a.config, b.config])
        mem = np.zeros(mod.N_M + a.memory_size + b.memory_size)
        # the memory as the kernels' reset leaves it (a single run starts from it as given: a
        # swing controller whose first mode is not code 0, or whose metrics start at NaN, needs it)
        mod.reset(mem, *mod.prepare(cfg))
        metrics = {"catches": mod.M_CATCHES, "t_switch": mod.M_T_SWITCH}
        metrics.update({f"swing_{k}": mod.N_M + v for k, v in a.metrics.items()})
        self.memory = mem
        full = None   # a swing or catch step with laws pruned: the switch of the full ones too
        if a.full is not None or b.full is not None:
            full = _render(*(dataclasses.replace(c, step=c.full_step) for c in (a, b))).step
        return CompiledController(mod.prepare, mod.reset, mod.step, cfg, mem, mode_slot=mod.M_MODE,
                                  catch_mode=self._k, metrics=metrics, full=full)
