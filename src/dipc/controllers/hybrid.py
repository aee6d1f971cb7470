"""``hybrid``: trajopt's plan tracked by its TVLQR, then its LQR — and, when the state leaves
the tracker's reach, the impulse method, which swings up from any state, and its catch.

The off-plan measure (:func:`~dipc.controllers._trajopt_kernels.off_plan`): V = eᵀ·P·e with P
the cost-to-go matrix of trajopt's catch LQR and e the error to the plan's state x_ref(t) while
t < T (the tracker's phase), to upright after it (the balance phase), the angle errors
wrapped. The run stays trajopt's while V ≤ ``track_level`` (tracking) or ``balance_level``
(balancing); once V has been above its level for ``hand_over_samples`` samples in a row
(1: the first sample above; a sample back within resets the count), the recovering controller — the registry's
``impulse`` with the [settings] of the box ``recover_box`` — is reset and runs to the end (its
own switch catches and, when the catch is lost, swings up again). With ``resync`` (default
off), a hand-over while tracking first looks for the plan's point nearest the state in the
same measure (:func:`~dipc.controllers._trajopt_kernels.nearest_point`): when it is within
``track_level`` the plan's clock is set to that point's time and trajopt tracks on from it.
Without a plan the measure is taken about upright from the start, so the impulse method swings up.

Modes: ``track``, ``balance`` (trajopt's LQR, or the impulse method's catch), then the impulse
swing-up's modes as ``recover_<mode>``; metrics ``recovered`` (1/0), ``t_recover`` and
trajopt's and the impulse method's (``recover_…``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.controller import CompiledController
from ..core.settings import per_input, per_state, setting
from ..errors import ConfigError, field_error
from . import _trajopt_kernels as kern
from ._swing_base import _integer, _real, check_flags, check_positive, need
from .trajopt import MODE_NAMES, TrajoptSettings, unset_weights

_TEMPLATE = Path(__file__).with_name("_hybrid_template.py")

#: the hybrid's tracker and catch (Q, R) diagonals where they are not trajopt's own
#: (:data:`~dipc.controllers.trajopt.TRACKER_WEIGHTS`): the pendubot's, θ2's weight half
#: trajopt's, chosen by robustness v2 among 16 weightings on seeds 0, 1, 2 and checked on
#: 20261217, 3, 4 (docs/generalization.md, "The hybrid: trajopt that recovers")
HYBRID_WEIGHTS = {"pendubot": ((25.0, 2.5, 12.5, 0.4), (10.0,))}


@dataclass(frozen=True)
class HybridSettings(TrajoptSettings):
    """trajopt's settings (the plan, the tracker, the catch) and the hand-over to the impulse
    method (module docstring)."""

    q: tuple | None = per_state(-1.0, doc="diagonal of the tracker's and the catch's Q (−1: "
                                "HYBRID_WEIGHTS, else trajopt's)")
    r: tuple | None = per_input(-1.0, doc="diagonal of the tracker's and the catch's R (−1: "
                                "HYBRID_WEIGHTS, else trajopt's; also the effort objective's)")
    track_level: float = setting(30.0, "", "leave the plan when eᵀPe of the error to the "
                                 "plan's state exceeds this while tracking (inf: never)")
    balance_level: float = setting(3.0, "", "leave trajopt's LQR when eᵀPe of the error to "
                                   "upright exceeds this after the plan (inf: never)")
    rate_weight: float = setting(0.0, "", "the rates' share of the error in the measure: "
                                 "e's rate entries × this (1: the catch's cost-to-go; 0: the "
                                 "angles alone, blind to noise on the measured rates)")
    hand_over_samples: int = setting(1, "", "hand over once V has been above its level for "
                                     "this many control samples in a row (1: at the first)")
    resync: bool = setting(False, "", "while tracking, before a hand-over: set the plan's "
                           "clock to the time of its point nearest the state when that point's "
                           "eᵀPe is within track_level, and go on tracking (false: hand over)")
    recover_box: str = setting("dfki", "", "the shipped box whose [settings] the recovering "
                               "'impulse' takes (its controller must be 'impulse'; '' for "
                               "impulse's defaults)")

    def __post_init__(self) -> None:
        super().__post_init__()
        check_positive(self, ("track_level", "balance_level"), inf="inf: never recover")
        rw, n = self.rate_weight, self.hand_over_samples
        need(self, "rate_weight", _real(rw) and 0 <= rw <= 1, "a number in [0, 1]")
        need(self, "hand_over_samples", _integer(n) and 1 <= n <= 1000, "an integer in [1, 1000]")
        check_flags(self, ("resync",))
        need(self, "recover_box", isinstance(self.recover_box, str), "a box name or ''")


def recover_settings(plant, box: str) -> dict:
    """The [settings] of the shipped box ``box`` for the recovering ``impulse`` ({} for '')."""
    if not box:
        return {}
    from ..boxes import load

    b = load(box, "recover_box")
    if b.controller != "impulse" or (b.plant or "dipc") != plant.name:
        raise field_error(ConfigError, "recover_box", box, f"a box of the {plant.name} whose "
                          f"controller is 'impulse' (this one: {b.controller!r} on the "
                          f"{b.plant or 'dipc'})")
    return dict(b.settings)


def _render(a: CompiledController, b: CompiledController):
    from .. import _render as loop

    lines = [f"from {kern.__name__} import {loop.where(a.step, 'step')[1]} as plan_step"]
    for part in ("prepare", "reset", "step"):
        mod, name = loop.where(getattr(b, part), part)
        lines.append(f"from {mod} import {name} as recover_{part}")
    sb = ", ".join(f"b{i}" for i in range(loop.ctx_arity(b)))
    srcs = [kern.__name__] + [loop.where(getattr(b, p), p)[0] for p in ("prepare", "reset", "step")]
    tag = f"dipc_hybrid_{loop.where(a.step, 'step')[1]}_{loop.where(b.step, 'step')[1]}"
    name, text = loop.render(_TEMPLATE, lines, {"RECOVER_CTX)": sb + ")"}, tag, srcs,
                             many=("RECOVER_CTX)",))
    return loop.load_rendered(name, text)


class Hybrid:
    """``plan`` (the :class:`~dipc.controllers.trajopt.Trajopt`), ``recover`` (the impulse
    method's :class:`~dipc.controllers.switch.Switch`), ``P`` (the off-plan measure's: the
    catch's P, its rate rows and columns × ``rate_weight``)."""

    def __init__(self, plant, params=None, settings: HybridSettings | None = None,
                 control_rate: float = 1000.0):
        from .impulse import make as impulse
        from .trajopt import Trajopt

        s = HybridSettings() if settings is None else settings
        own = {f.name: getattr(s, f.name) for f in dataclasses.fields(TrajoptSettings)}
        # HYBRID_WEIGHTS' q and r where those are unset (on another plant: trajopt's own)
        hw = dict(zip(("q", "r"), HYBRID_WEIGHTS.get(plant.name, (s.q, s.r)), strict=True))
        plan_s = TrajoptSettings(**(own | {k: w for k, w in hw.items() if unset_weights(own[k])}))
        self.settings_ = s
        self.plant = plant
        rs = recover_settings(plant, s.recover_box)      # a bad box refused before planning
        self.plan = Trajopt(plant, params, plan_s, control_rate=control_rate)
        self.recover = impulse(plant, params=params, control_rate=control_rate, **rs)
        d = np.where(np.array(plant.state.angles, dtype=bool), 1.0, s.rate_weight)
        self.P = d[:, None] * np.array(self.plan.catch.P, dtype=float) * d[None, :]
        # the Switch's modes: its swing's, then its catch's ``balance`` (the last, code ``_k``)
        self.mode_names = MODE_NAMES + tuple(f"recover_{n}" for n in self.recover.mode_names[:-1])
        self.reset()

    def reset(self) -> None:
        self.plan.reset()
        self.recover.reset()
        self.recovering, self.t_recover, self.above, self.shift = False, math.nan, 0, 0.0
        self.mode_code = kern.TRACK if self.plan.plan.solved else kern.BALANCE

    def off_plan(self, t, measured) -> float:
        """The off-plan measure V at (t, measured) (module docstring)."""
        head, ref, _k, target, angle, _ueq, _out = self.plan._ctx
        return float(kern.off_plan(float(t), np.asarray(measured, dtype=float), head, ref,
                                   target, angle, np.ascontiguousarray(self.P).ravel(),
                                   np.empty(target.shape[0])))

    def _resynced(self, t, measured) -> bool:
        """With ``resync`` while tracking: the plan's clock set to its point nearest the state
        when that point is within ``track_level`` (True), else False."""
        pl = self.plan.plan
        if not (self.settings_.resync and pl.solved and t + self.shift < pl.T):
            return False
        _head, ref, _k, _target, angle, _ueq, _out = self.plan._ctx
        i, v = kern.nearest_point(np.asarray(measured, dtype=float), ref, angle,
                                  np.ascontiguousarray(self.P).ravel(), np.empty(angle.shape[0]))
        if v > self.settings_.track_level:
            return False
        self.shift = pl.T * i / (ref.shape[0] - 1) - float(t)
        return True

    def __call__(self, t, measured):
        if not self.recovering:
            tp, s = t + self.shift, self.settings_
            tracking = self.plan.plan.solved and tp < self.plan.plan.T
            above = self.off_plan(tp, measured) > (s.track_level if tracking else s.balance_level)
            self.above = self.above + 1 if above else 0
            if self.above >= s.hand_over_samples and self._resynced(t, measured):
                self.above = 0
            if self.above < s.hand_over_samples:
                u = self.plan(t + self.shift, measured)
                self.mode_code = self.plan.mode_code
                return u
            self.recovering, self.t_recover = True, float(t)
            self.recover.reset()
        u = self.recover(t, measured)
        c = self.recover.mode_code
        self.mode_code = kern.BALANCE if c == self.recover._k else len(MODE_NAMES) + c
        return u

    def settings(self) -> dict:
        own = ("track_level", "balance_level", "hand_over_samples", "resync", "recover_box")
        return {**self.plan.settings(), "type": "hybrid",
                **{k: getattr(self.settings_, k) for k in own}, "recover": self.recover.settings()}

    def compiled(self):
        a, b = self.plan.compiled(), self.recover.compiled()
        if b is None:
            return None
        mod = _render(a, b)
        s, n = self.settings_, self.plant.n_state
        w = np.zeros(mod.N_W)
        w[mod.W_N], w[mod.W_TRACK], w[mod.W_BALANCE] = n, s.track_level, s.balance_level
        w[mod.W_PERSIST], w[mod.W_RESYNC] = s.hand_over_samples, float(s.resync)
        w[mod.W_NA_CFG], w[mod.W_NB_CFG] = a.config.shape[0], b.config.shape[0]
        w[mod.W_NA_MEM], w[mod.W_NB_MEM] = a.memory_size, b.memory_size
        w[mod.W_B_MODE_SLOT], w[mod.W_B_CATCH] = b.mode_slot, b.catch_mode
        cfg = np.concatenate([w, np.ravel(self.P), a.config, b.config])
        mem = np.zeros(mod.N_M + a.memory_size + b.memory_size + n)   # + the off-plan error's scratch
        mod.reset(mem, *mod.prepare(cfg))
        metrics = {"recovered": mod.M_RECOVERING, "t_recover": mod.M_T_RECOVER}
        metrics.update({k: mod.N_M + v for k, v in a.metrics.items()})
        metrics.update({f"recover_{k}": mod.N_M + a.memory_size + v for k, v in b.metrics.items()})
        return CompiledController(mod.prepare, mod.reset, mod.step, cfg, mem, mode_slot=mod.M_MODE,
                                  catch_mode=kern.BALANCE, metrics=metrics)


def make(plant, params=None, control_rate=1000.0, **settings):
    """The registry's ``hybrid`` (:class:`Hybrid`)."""
    return Hybrid(plant, params, HybridSettings(**settings), control_rate=control_rate)
