"""``impulse``: the paper's impulse–momentum swing-up for any chain whose last joint is passive,
then the generic LQR catch through :class:`~dipc.controllers.switch.Switch`.

The derivation is ``docs/generalization.md``: with every coordinate below the last actuated link
k held, links k and n = k + 1 are a pendubot on a fixed base (G1), and the paper's Case I (21),
Case II (23), (31), the energy identity (ERRATA 7), the stopping loss (19) and E2T hold for that
pair with link k's absolute angle ψ in the place of θ1 (G2–G5). The controller runs the paper's
Sec. V algorithm on that pair (modes of :data:`~dipc.controllers._impulse_kernels.MODE_NAMES`):
``approach`` (held coordinates to their targets, link k to rest inside [π/2 − α, π/2 + α]),
``hold``, ``drive_ccw``/``drive_cw`` (Case I), ``brake`` (Case II), ``drain_*`` (Case I with a
negative gain, when E_n is above its target), ``coast`` (held, the passive link rising), then
the Switch's ``balance`` (the LQR, on its cost-to-go).

Plants: ``pendubot`` (nothing held), ``dipc`` (the cart held), ``triple`` (cart and link 1 held:
link 1 at π/2). The plant's kernels give M, h, the energies and the RK4 step; nothing of the
plant is written here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.controller import CompiledController
from ..core.settings import per_input, per_state, setting
from ..errors import ConfigError, field_error
from . import _impulse_kernels as ik

HALF_PI = 0.5 * math.pi
#: the plants the controller serves, and their step kernels
STEPS = {"pendubot": ik.step_pendubot, "dipc": ik.step_dipc, "triple": ik.step_triple}


@dataclass(frozen=True)
class ImpulseSettings:
    """The settings of ``impulse``: the paper's gains (Sec. VI: k1 = k2 = 1, k3 = 1000,
    α = 0.2), the supervisor's choices (``dipc.SwingUpConfig``, docs/decisions.md) with their
    defaults, and the catch (LQR weights; −1: the plant's defaults)."""

    k1: float = setting(1.0, "", "Case I gain of (21), > 0")
    k2: float = setting(1.0, "1/s", "hold gain of the held coordinates, q̈ = −k2·q̇ (23)")
    k3: float | None = setting(None, "1/s", "brake gain of the pumping link, ψ̈ = −k3·ψ̇ (31) "
                               "(None: the paper's 1000, or the control rate if lower)")
    alpha: float = setting(0.2, "rad", "half-width of the pumping interval about upright")
    k1_drain: float = setting(-2.0, "", "Case I gain of the energy-removing maneuvers (< −1)")
    rest_tol: float = setting(1e-3, "rad/s", "|ψ̇| below which link k counts as at rest")
    energy_tol: float = setting(0.02, "", "E_n within energy_tol·E_nT of E_nT counts as reached")
    catch_level: float = setting(1.0, "", "the LQR catches at V = eᵀPe ≤ catch_level")
    lost_level: float = setting(20.0, "", "back to the swing-up when V > lost_level")
    approach_w_hold: float = setting(4.0, "1/s", "approach: natural frequency of the held coordinates")
    approach_w1: float = setting(8.0, "1/s", "approach: natural frequency of link k")
    approach_a_hold_max: float = setting(5.0, "", "approach: clip of the held coordinates' q̈")
    approach_a1_max: float = setting(60.0, "rad/s²", "approach: clip of link k's ψ̈")
    phi_target: float = setting(-0.5, "", "the approach brings link k to π/2 + phi_target·alpha")
    hold_tol: float = setting(1e-3, "", "a held coordinate is at its target within this")
    holdd_tol: float = setting(1e-2, "", "and at rest below this rate")
    phi_tol: float = setting(0.1, "", "the approach ends within phi_tol·alpha of its target")
    brake_at_peak: bool = setting(True, "", "brake when |ψ̇| peaks (the paper: at the edge only)")
    a_min: float = setting(0.05, "rad/s²", "a Case I ψ̈ from rest below a_min starts no maneuver")
    t_stall: float = setting(0.5, "s", "a hold or a maneuver that lasts this long is given up")
    t_coast_max: float = setting(3.0, "s", "the longest coast")
    margin: float = setting(0.05, "", "a maneuver starts only with margin·alpha of room")
    top_margin: float = setting(0.002, "J", "after a missed catch: pump to E_nT(φ) + top_margin")
    brake_decel: float = setting(0.0, "rad/s²", "known largest braking ψ̈ under the torque limit "
                                 "(0: the paper's impulsive brake); the stop point uses it")
    zoh_correction: bool = setting(True, "", "correct the held inputs over each sample (Newton step)")
    slew: float = setting(0.0, "per s", "largest rate of change of each input [N/s, N·m/s] (0: none): "
                          "smooths the impulses of the brake and of each maneuver's start")
    u_max: tuple | None = per_input(math.inf, doc="the input limits the controller knows (clips to them)")
    rate_filter: float = setting(0.0, "s", "time constant of a low-pass on the measured rates the "
                                 "swing-up reads (0: none; the catch reads the measurement)")
    q: tuple | None = per_state(-1.0, doc="diagonal of the catch LQR's Q (−1: the plant's default)")
    r: tuple | None = per_input(-1.0, doc="diagonal of the catch LQR's R (−1: the plant's default)")
    friction_passive: tuple = setting((0.0, 0.0), "N·m, N·m·s/rad", "the passive joint's "
                                      "friction the controller knows (Coulomb, viscous): its loss "
                                      "over the coast is added to the energy target")

    def __post_init__(self) -> None:
        if self.k3 is not None and not (math.isfinite(self.k3) and self.k3 > 0):
            raise field_error(ConfigError, "k3", self.k3, "a finite number > 0 (or None)")
        pos = ("k1", "k2", "alpha", "rest_tol", "energy_tol", "catch_level", "lost_level",
               "approach_w_hold", "approach_w1", "approach_a_hold_max", "approach_a1_max",
               "hold_tol", "holdd_tol", "phi_tol", "t_stall", "t_coast_max", "top_margin")
        for name in pos:
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise field_error(ConfigError, name, v, "a finite number > 0")
        if self.alpha >= HALF_PI:
            raise field_error(ConfigError, "alpha", self.alpha, "in (0, π/2) rad")
        for name in ("a_min", "margin", "brake_decel", "slew", "rate_filter"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise field_error(ConfigError, name, v, "a finite number ≥ 0")
        if not (-1.0 < self.phi_target < 1.0):
            raise field_error(ConfigError, "phi_target", self.phi_target, "in (−1, 1) (a fraction of alpha)")
        if not self.margin < 1.0:
            raise field_error(ConfigError, "margin", self.margin, "< 1 (a fraction of alpha)")
        if not (math.isfinite(self.k1_drain) and self.k1_drain < -1.0):
            raise field_error(ConfigError, "k1_drain", self.k1_drain, "a finite number < −1")
        if self.lost_level <= self.catch_level:
            raise field_error(ConfigError, "lost_level", self.lost_level, f"> catch_level = {self.catch_level}")
        fr = tuple(self.friction_passive) if isinstance(self.friction_passive, (tuple, list)) else ()
        if len(fr) != 2 or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                   and math.isfinite(v) and v >= 0 for v in fr):
            raise field_error(ConfigError, "friction_passive", self.friction_passive,
                              "two finite numbers ≥ 0 (Coulomb [N·m], viscous [N·m·s/rad])")
        object.__setattr__(self, "friction_passive", tuple(float(v) for v in fr))


def chain_roles(plant):
    """(k, n, th0, hold, act): the pumping coordinate k, the passive n, the index of θ1 among
    the coordinates, the held coordinates' targets (x = 0, θ1 = π/2, later links straight) and
    the actuated mask — from the plant's chain description, refused unless the last joint is
    passive and the one before it actuated."""
    from ..plants.chain import shipped

    if plant.name not in STEPS:
        raise field_error(ConfigError, "plant", plant.name, "one of " + ", ".join(STEPS)
                          + " (a chain whose last joint is passive)")
    ch = shipped(plant.name)
    act = np.array(ch.actuated, dtype=float)
    nq = ch.n_q
    if ch.actuated[-1] or not ch.actuated[-2] or sum(ch.actuated) != nq - 1:
        raise field_error(ConfigError, "plant", plant.name, "a chain with only its last joint passive")
    th0 = 1 if ch.has_cart else 0
    hold = np.zeros(nq)
    hold[th0] = HALF_PI
    return nq - 2, nq - 1, th0, hold, act


def _default_weights(plant):
    if plant.name == "dipc":
        from ..control import DEFAULT_Q, DEFAULT_R

        return np.array(DEFAULT_Q), np.array(DEFAULT_R)
    if plant.name == "pendubot":
        # Bryson's rule: 0.2 rad and 2 rad/s of link 1, 0.2 rad and 5 rad/s of link 2, 6 N·m
        return np.array([1 / 0.2**2, 1 / 2.0**2, 1 / 0.2**2, 1 / 5.0**2]), np.array([1 / 6.0**2])
    return np.ones(plant.n_state), np.ones(plant.n_input)


class ImpulseSwing:
    """The swing-up alone (modes :data:`MODE_NAMES`); :func:`make` pairs it with the catch.

    ``P``, ``target``, ``angles``: the catch's cost-to-go (the swing asks whether the top over the
    held link k lies in the catch region before it coasts)."""

    mode_names = ik.MODE_NAMES

    def __init__(self, plant, params, settings: ImpulseSettings, control_rate: float, P):
        s = settings
        rate = float(control_rate)
        k3 = min(1000.0, rate) if s.k3 is None else s.k3
        if max(k3, s.k2) > rate * (1 + 1e-12):
            raise field_error(ConfigError, "k3", k3, f"≤ the control rate {rate:g} Hz: sampled every "
                              "1/f, the brake ψ̈ = −k3·ψ̇ scales ψ̇ by (1 − k3/f) per sample, which "
                              "alternates for k3/f > 1 and diverges for k3/f > 2")
        self.k3 = k3
        self.plant, self.params, self.settings_ = plant, params, s
        k, n, th0, hold, act = chain_roles(plant)
        fields = plant.param_fields
        p = np.asarray(params.as_array(), dtype=float)
        link_n, link_k = n - th0 + 1, k - th0 + 1
        p0 = p.copy()
        p0[fields.index(f"m{link_n}")] = 0.0
        p0[fields.index(f"I{link_n}")] = 0.0
        if f"Ir{link_n}" in fields:
            # the passive joint's rotor turns with that joint: with link k held its kinetic
            # energy is the passive pendulum's (J = M_nn = I_n + m_n·d_n² + Ir_n·gr_n²), and
            # E_n without it is not conserved over a frictionless coast
            p0[fields.index(f"Ir{link_n}")] = 0.0
        # E_nT over link k upright, the held coordinates at their targets, at rest (G5)
        top = np.zeros(plant.n_state)
        top[0::2] = hold
        top[2 * k] = HALF_PI - sum(top[2 * j] for j in range(th0, k))
        kern = plant.k
        e_up = sum(kern.energy(tuple(p), tuple(top))) - sum(kern.energy(tuple(p0), tuple(top)))
        self.e_top = float(e_up)
        cfg = np.zeros(ik.N_CFG)
        get = dict(zip(fields, p, strict=True))
        cfg[ik.C_NQ], cfg[ik.C_K], cfg[ik.C_N], cfg[ik.C_TH0] = n + 1, k, n, th0
        cfg[ik.C_LK], cfg[ik.C_DN] = get[f"l{link_k}"], get[f"d{link_n}"]
        cfg[ik.C_MN], cfg[ik.C_G] = get[f"m{link_n}"], get["g"]
        cfg[ik.C_K1], cfg[ik.C_K1_DRAIN], cfg[ik.C_K2], cfg[ik.C_K3] = s.k1, s.k1_drain, s.k2, k3
        cfg[ik.C_ALPHA], cfg[ik.C_ET_UP], cfg[ik.C_E_TOL] = s.alpha, e_up, s.energy_tol * e_up
        cfg[ik.C_REST_TOL], cfg[ik.C_A_MIN] = s.rest_tol, s.a_min
        cfg[ik.C_MARGIN], cfg[ik.C_T_STALL], cfg[ik.C_T_COAST_MAX] = s.margin * s.alpha, s.t_stall, s.t_coast_max
        cfg[ik.C_DT] = 1.0 / float(control_rate)
        cfg[ik.C_PHI_TARGET], cfg[ik.C_PHI_TOL] = s.phi_target * s.alpha, s.phi_tol * s.alpha
        cfg[ik.C_TOP_MARGIN], cfg[ik.C_V_CATCH] = s.top_margin, s.catch_level
        cfg[ik.C_BRAKE_AT_PEAK] = 1.0 if s.brake_at_peak else 0.0
        cfg[ik.C_ZOH] = 1.0 if s.zoh_correction else 0.0
        cfg[ik.C_W_HOLD], cfg[ik.C_W1] = s.approach_w_hold, s.approach_w1
        cfg[ik.C_A_HOLD_MAX], cfg[ik.C_A1_MAX] = s.approach_a_hold_max, s.approach_a1_max
        cfg[ik.C_HOLD_TOL], cfg[ik.C_HOLDD_TOL] = s.hold_tol, s.holdd_tol
        cfg[ik.C_NS], cfg[ik.C_NI], cfg[ik.C_NP] = plant.n_state, plant.n_input, len(p)
        cfg[ik.C_BRAKE_DECEL] = s.brake_decel
        cfg[ik.C_SLEW] = s.slew
        cfg[ik.C_RATE_FILTER] = s.rate_filter
        cfg[ik.C_FC_N], cfg[ik.C_FV_N] = s.friction_passive
        umax = np.full(plant.n_input, math.inf) if s.u_max is None else np.asarray(s.u_max, float)
        if umax.shape != (plant.n_input,) or np.any(np.isnan(umax)) or np.any(umax <= 0):
            raise field_error(ConfigError, "u_max", list(np.atleast_1d(umax)),
                              f"{plant.n_input} numbers > 0 (inf for none), one per input")
        cfg[ik.C_U0_MAX:ik.C_U0_MAX + plant.n_input] = umax
        cfg[ik.C_U0_MAX + plant.n_input:ik.C_U2_MAX + 1] = math.inf
        target = np.array(plant.state.target, dtype=float)
        angles = np.array(plant.state.angles, dtype=float)
        self.config = np.concatenate([cfg, p, p0, hold, act, np.ravel(P), target, angles])
        self.memory = np.zeros(ik.N_MEM)
        self._step = STEPS[plant.name]
        self._ctx = ik.prepare(self.config)
        self.reset()

    @property
    def mode_code(self) -> int:
        return int(self.memory[ik.S_MODE])

    def reset(self) -> None:
        ik.reset(self.memory, *self._ctx)

    def __call__(self, t, measured):
        y = tuple(float(v) for v in measured)
        return self._step(float(t), y, self.memory, *self._ctx)

    def settings(self) -> dict:
        return {"type": "impulse_swing", "e_top": self.e_top, "k3": self.k3}

    def compiled(self) -> CompiledController:
        return CompiledController(ik.prepare, ik.reset, self._step, self.config, self.memory,
                                  mode_slot=ik.S_MODE, catch_mode=-1,
                                  metrics={"t_pump_end": ik.S_T_PUMP_END,
                                           "maneuvers": ik.S_MANEUVERS, "drains": ik.S_DRAINS,
                                           "missed": ik.S_N_MISSED})


def make(plant, params=None, control_rate=1000.0, **settings):
    """The registry's ``impulse``: :class:`ImpulseSwing`, then the LQR catch (discrete at the
    control rate) through :class:`~dipc.controllers.switch.Switch`."""
    from .lqr import LQR
    from .switch import Switch

    s = settings if isinstance(settings, ImpulseSettings) else ImpulseSettings(**settings)
    params = plant.params if params is None else params
    q0, r0 = _default_weights(plant)
    q = q0 if s.q is None or all(v < 0 for v in s.q) else np.asarray(s.q, float)
    r = r0 if s.r is None or all(v < 0 for v in s.r) else np.asarray(s.r, float)
    catch = LQR(plant, params=params, q=q, r=r, control_rate=control_rate)
    swing = ImpulseSwing(plant, params, s, control_rate, catch.P)
    return Switch(swing, catch, enter=s.catch_level, leave=s.lost_level)
