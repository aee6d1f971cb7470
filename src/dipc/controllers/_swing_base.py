"""The settings both impulse–momentum swing-ups share, declared once.

:class:`SwingSettings` is the base of the paper's :class:`dipc.SwingUpConfig` and of
:class:`~dipc.controllers.impulse.ImpulseSettings`: the paper's gains (Sec. VI: k1 = k2 = 1,
k3 = 1000, α = 0.2) and the supervisor's choices (docs/decisions.md), with their checks and
their slots in the shared block of the configuration array
(:data:`dipc.controllers._supervisor.CFG_FIELDS`, :meth:`SwingSettings.fill_shared`). "The
pumping link" is the paper's link 1 (a chain's link k), "the passive link" its link 2 (link n).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass

from ..core.settings import setting
from ..errors import ConfigError, field_error
from . import _supervisor as sv

#: the shared fields that must be finite and > 0 (k3 is checked by each class: the impulse's may
#: be None)
POSITIVE = ("k1", "k2", "alpha", "rest_tol", "energy_tol", "catch_level", "lost_level",
            "approach_w1", "approach_a1_max", "phi_tol", "t_stall", "t_coast_max", "top_margin")


def _real(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool)   # numpy's numbers too


def _integer(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def need(obj, name: str, ok, allowed: str) -> None:
    """Unless ``ok``: one line naming the field ``name`` of ``obj``, its value and ``allowed``."""
    if not ok:
        raise field_error(ConfigError, name, getattr(obj, name), allowed)


def check_positive(obj, names, or_zero: bool = False, inf: str | None = None) -> None:
    """Each named field a finite number > 0 (≥ 0 ``or_zero``; a bool or a string refused), or
    one line; with ``inf``, the refusal's note on what inf means there, inf is allowed too."""
    for name in names:
        v = getattr(obj, name)
        ok = _real(v) and (v >= 0 if or_zero else v > 0) and (inf is not None or math.isfinite(v))
        sign = "≥" if or_zero else ">"
        need(obj, name, ok, f"a number {sign} 0 ({inf})" if inf is not None
             else f"a finite number {sign} 0")


def check_levels(obj) -> None:
    """A catch's levels: ``catch_level`` a finite number > 0, ``lost_level`` a finite number above
    it (the switch catches at V ≤ catch_level and lets go above lost_level), or one line."""
    check_positive(obj, ("catch_level",))
    v = obj.lost_level
    need(obj, "lost_level", _real(v) and math.isfinite(v) and v > obj.catch_level,
         f"a finite number > catch_level = {obj.catch_level}")


def check_pairs(obj, names, allowed: str) -> None:
    """Each named field two finite numbers ≥ 0 (a friction's Coulomb and viscous levels),
    stored as a tuple of floats, or one line saying ``allowed``."""
    for name in names:
        v = getattr(obj, name)
        v = tuple(v) if isinstance(v, (tuple, list)) else ()
        if len(v) != 2 or any(not _real(x) or not math.isfinite(x) or x < 0 for x in v):
            raise field_error(ConfigError, name, getattr(obj, name), allowed)
        object.__setattr__(obj, name, tuple(float(x) for x in v))


def check_flags(obj, names) -> None:
    for name in names:
        need(obj, name, isinstance(getattr(obj, name), bool), "true or false")


@dataclass(frozen=True)
class SwingSettings:
    """The swing-up's shared settings (angles in rad, rates in rad/s, energies in J, times in s)."""

    k1: float = setting(1.0, "", "Case I gain of (21), > 0")
    k2: float = setting(1.0, "1/s", "hold gain of the held coordinates, q̈ = −k2·q̇ (23)")
    k3: float | None = setting(1000.0, "1/s", "brake gain of the pumping link, θ̈1 = −k3·θ̇1 (31)")
    alpha: float = setting(0.2, "rad", "half-width of the pumping interval about upright")
    k1_drain: float = setting(-2.0, "", "Case I gain of the energy-removing (drain) maneuvers, "
                              "< −1: every drain loses energy and Case I's denominator never vanishes")
    rest_tol: float = setting(1e-3, "rad/s", "rate below which the pumping link counts as at rest")
    energy_tol: float = setting(0.02, "", "the passive link's energy within energy_tol·E2T of "
                                "its target counts as reached")
    catch_level: float = setting(1.0, "", "the LQR catches at V = eᵀPe ≤ catch_level")
    lost_level: float = setting(20.0, "", "the LQR has lost the pendulum at V > lost_level: "
                                "swing up again")
    approach_w1: float = setting(8.0, "1/s", "approach: natural frequency of the pumping link")
    approach_a1_max: float = setting(60.0, "rad/s²", "approach: clip of the pumping link's "
                                     "acceleration")
    phi_target: float = setting(-0.5, "", "the approach brings the pumping link to rest at "
                                "π/2 + phi_target·alpha")
    phi_tol: float = setting(0.1, "", "the approach ends within phi_tol·alpha of its target")
    brake_at_peak: bool = setting(True, "", "brake when the pumping rate peaks (the paper brakes "
                                  "only at the edge of the interval)")
    a_min: float = setting(0.05, "rad/s²", "a Case I acceleration from rest below a_min starts "
                           "no maneuver")
    t_stall: float = setting(0.5, "s", "a hold or a maneuver that lasts this long is given up")
    t_coast_max: float = setting(3.0, "s", "the longest coast")
    margin: float = setting(0.05, "", "a maneuver starts only with margin·alpha of room in its "
                            "direction")
    top_margin: float = setting(0.002, "J", "after a missed catch: pump to the energy of the "
                                "passive link upright over the held pumping link plus this "
                                "(and accept ± this much)")
    zoh_correction: bool = setting(True, "", "correct the held inputs of the paper's laws by "
                                   "one Newton step on the model's prediction of the sample, so "
                                   "that the prescribed accelerations hold over each sample "
                                   "(False: the inputs of the sampling instant)")

    def __post_init__(self) -> None:
        check_positive(self, POSITIVE)
        need(self, "alpha", self.alpha < 0.5 * math.pi, "in (0, π/2) rad")
        check_positive(self, ("a_min", "margin"), or_zero=True)
        need(self, "phi_target", -1.0 < self.phi_target < 1.0, "in (−1, 1) (a fraction of alpha)")
        need(self, "margin", self.margin < 1.0, "< 1 (a fraction of alpha)")
        d = self.k1_drain
        need(self, "k1_drain", _real(d) and math.isfinite(d) and d < -1.0, "a finite number < −1")
        need(self, "lost_level", self.lost_level > self.catch_level,
             f"> catch_level = {self.catch_level}")
        check_flags(self, ("brake_at_peak", "zoh_correction"))

    def replace(self, **changes):
        """A copy with ``changes``; an unknown name is refused, naming the fields."""
        names = {f.name for f in dataclasses.fields(self)}
        for k in changes:
            if k not in names:
                raise field_error(ConfigError, k, changes[k], f"a {type(self).__name__} field: "
                                  + ", ".join(sorted(names)))
        return dataclasses.replace(self, **changes)

    def fill_shared(self, cfg, k3: float, dt: float, e_top: float) -> None:
        """Write the shared block of a configuration array (:data:`sv.CFG_FIELDS`): ``k3`` the
        brake gain in use, ``dt`` the sample time, ``e_top`` the energy target E2T (the tolerance
        and the fractions of alpha are made absolute here). ``brake_decel`` and
        ``approach_brake`` are left to the class that has them (0: off)."""
        a = self.alpha
        cfg[sv.C_K1], cfg[sv.C_K1_DRAIN], cfg[sv.C_K2], cfg[sv.C_K3] = self.k1, self.k1_drain, self.k2, k3
        cfg[sv.C_ALPHA], cfg[sv.C_E_TOL], cfg[sv.C_REST_TOL] = a, self.energy_tol * e_top, self.rest_tol
        cfg[sv.C_A_MIN], cfg[sv.C_MARGIN] = self.a_min, self.margin * a
        cfg[sv.C_T_STALL], cfg[sv.C_T_COAST_MAX], cfg[sv.C_DT] = self.t_stall, self.t_coast_max, dt
        cfg[sv.C_PHI_TARGET], cfg[sv.C_PHI_TOL] = self.phi_target * a, self.phi_tol * a
        cfg[sv.C_TOP_MARGIN], cfg[sv.C_V_CATCH] = self.top_margin, self.catch_level
        cfg[sv.C_BRAKE_AT_PEAK] = 1.0 if self.brake_at_peak else 0.0
        cfg[sv.C_ZOH] = 1.0 if self.zoh_correction else 0.0
        cfg[sv.C_W1], cfg[sv.C_A1_MAX] = self.approach_w1, self.approach_a1_max
