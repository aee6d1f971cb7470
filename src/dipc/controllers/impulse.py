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
from pathlib import Path

import numpy as np

from ..core.settings import per_input, per_state, setting
from ..errors import ConfigError, field_error
from . import _impulse_kernels as ik
from . import _supervisor as sv
from ._pump import KernelFace
from ._swing_base import SwingSettings, check_pairs, check_positive, need
from .albahkali.control import DEFAULT_Q, DEFAULT_R

_FACE = Path(__file__).with_name("_impulse_face.py")
#: the template's marker of the step's return: one item per input of the plant
_OUTPUTS = "return (u[0], u[1], u[2])  # OUTPUTS"
_faces: dict[tuple, object] = {}


@dataclass(frozen=True)
class ImpulseSettings(SwingSettings):
    """The settings of ``impulse``: the swing-up's shared settings (the paper's gains, Sec. VI:
    k1 = k2 = 1, k3 = 1000, α = 0.2; the supervisor's choices, ``dipc.SwingUpConfig``,
    docs/decisions.md), the held coordinates' approach, and the catch (LQR weights; −1: the
    plant's defaults)."""

    k3: float | None = setting(None, "1/s", "brake gain of the pumping link, ψ̈ = −k3·ψ̇ (31) "
                               "(None: the paper's 1000, or the control rate if lower)")
    approach_w_hold: float = setting(4.0, "1/s", "approach: natural frequency of the held coordinates")
    approach_a_hold_max: float = setting(5.0, "", "approach: clip of the held coordinates' q̈")
    hold_tol: float = setting(1e-3, "", "a held coordinate is at its target within this")
    holdd_tol: float = setting(1e-2, "", "and at rest below this rate")
    brake_decel: float = setting(0.0, "rad/s²", "known largest braking ψ̈ under the torque limit "
                                 "(0: the paper's impulsive brake); the stop point uses it")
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
    profile: str = setting("step", "", "the maneuvers' profile: 'step' (the paper's Case I, "
                           "then the brake), or a rest-to-rest motion of the pumping link to the "
                           "interval's edge with a smooth acceleration: 'quintic' (minimum jerk) "
                           "or 'cycloid' (cosine-shaped)")
    profile_time: float = setting(0.2, "s", "the duration of a shaped maneuver (profile "
                                  "'quintic' or 'cycloid')")
    reswing_profile: str = setting("step", "", "the maneuvers' profile of a swing-up after the "
                                   "catch lost the pendulum or a coast missed it (as ``profile``)")

    def __post_init__(self) -> None:
        if self.k3 is not None:
            check_positive(self, ("k3",))
        super().__post_init__()
        check_positive(self, ("approach_w_hold", "approach_a_hold_max", "hold_tol", "holdd_tol"))
        check_positive(self, ("brake_decel", "slew", "rate_filter"), or_zero=True)
        check_pairs(self, ("friction_passive",),
                    "two finite numbers ≥ 0 (Coulomb [N·m], viscous [N·m·s/rad])")
        for name in ("profile", "reswing_profile"):
            need(self, name, getattr(self, name) in ik.PROFILES, "one of " + ", ".join(ik.PROFILES))
        check_positive(self, ("profile_time",))


def chain_roles(plant):
    """(k, n, th0, hold, act): the pumping coordinate k, the passive n, the index of θ1 among
    the coordinates, the held coordinates' targets (x = 0, θ1 = π/2, later links straight) and
    the actuated mask — from the plant's state and actuation (any registered plant), refused
    unless the last joint is passive and the one before it actuated."""
    names = tuple(plant.state.names)
    nq = len(names) // 2
    act = np.zeros(nq)
    act[[i // 2 for i in plant.actuated]] = 1.0
    if "th1" not in names or nq < 2 or act[-1] or not act[-2] or act.sum() != nq - 1:
        raise field_error(ConfigError, "plant", plant.name, "a chain (θ1 … θn) whose last joint "
                          "alone is passive (pendubot, dipc, triple)")
    th0 = names.index("th1") // 2
    hold = np.zeros(nq)
    hold[th0] = ik.HALF_PI
    return nq - 2, nq - 1, th0, hold, act


def step_face(plant):
    """The step kernel of ``impulse`` on ``plant``: ``_impulse_face.py`` rendered with the
    plant's kernels (``energy``, ``rk4_step``, the tuples; ``mass_bias`` from them, or from the
    generated chain of the plant's name, as the DIPC's hand-tuned kernels have none) and its
    number of inputs; once per process, then served by numba's cache. A new plant needs no
    edit here."""
    import importlib

    from .. import _render

    kern = plant.kernels
    mb = kern if hasattr(plant.k, "mass_bias") else f"dipc.plants.generated.{plant.name}"
    key = (kern, mb, plant.n_input)
    if key not in _faces:
        importlib.import_module(mb)
        lines = [f"from {kern} import energy, input_tuple, param_tuple, rk4_step, state_tuple",
                 f"from {mb} import mass_bias"]
        outs = "return (" + "".join(f"u[{i}], " for i in range(plant.n_input)).rstrip() + ")"
        tag = f"dipc_impulse_{kern.rsplit('.', 1)[-1]}_{plant.n_input}"
        name, src = _render.render(_FACE, lines, {_OUTPUTS: outs}, tag,
                                   [kern, mb, ik.__name__, "dipc.controllers._supervisor"])
        _faces[key] = _render.load_rendered(name, src).step
    return _faces[key]


#: the catch's (Q, R) diagonals of a plant where they are not ones: the DIPC's the paper's
#: supervisor's (dipc.control.DEFAULT_Q, DEFAULT_R), the pendubot's by Bryson's rule (0.2 rad and
#: 2 rad/s of link 1, 0.2 rad and 5 rad/s of link 2, 6 N·m)
CATCH_WEIGHTS = {"dipc": (DEFAULT_Q, DEFAULT_R),
                 "pendubot": ((1 / 0.2**2, 1 / 2.0**2, 1 / 0.2**2, 1 / 5.0**2), (1 / 6.0**2,))}


def unset_weights(w) -> bool:
    """A weights setting (``q``, ``r``, ``catch_r``) left unset: None or −1 throughout."""
    return w is None or all(v < 0 for v in w)


def catch_weights(plant, q, r, defaults=None) -> tuple[np.ndarray, np.ndarray]:
    """The (Q, R) diagonals ``q``, ``r``, each unset one (:func:`unset_weights`) ``defaults``'
    or the plant's (:data:`CATCH_WEIGHTS`, else ones)."""
    q0, r0 = defaults or CATCH_WEIGHTS.get(plant.name) or (np.ones(plant.n_state),
                                                           np.ones(plant.n_input))
    return (np.asarray(q0 if unset_weights(q) else q, dtype=float),
            np.asarray(r0 if unset_weights(r) else r, dtype=float))


class ImpulseSwing(KernelFace):
    """The swing-up alone (modes :data:`MODE_NAMES`); :func:`make` pairs it with the catch.

    ``P``, ``target``, ``angles``: the catch's cost-to-go (the swing asks whether the top over the
    held link k lies in the catch region before it coasts)."""

    mode_names = ik.MODE_NAMES

    def __init__(self, plant, params, settings: ImpulseSettings, control_rate: float, P):
        rate = float(control_rate)
        k3 = min(1000.0, rate) if settings.k3 is None else settings.k3
        if max(k3, settings.k2) > rate * (1 + 1e-12):
            raise field_error(ConfigError, "k3", k3, f"≤ the control rate {rate:g} Hz: sampled every "
                              "1/f, the brake ψ̈ = −k3·ψ̇ scales ψ̇ by (1 − k3/f) per sample, which "
                              "alternates for k3/f > 1 and diverges for k3/f > 2")
        self.k3 = k3
        self.plant, self.params, self.settings_ = plant, params, settings
        roles = chain_roles(plant)
        k, n, th0 = roles[:3]
        need = (f"m{n - th0 + 1}", f"I{n - th0 + 1}", f"d{n - th0 + 1}", f"l{k - th0 + 1}", "g")
        missing = [f for f in need if f not in plant.param_fields]
        if missing:
            raise field_error(ConfigError, "plant", plant.name, "a chain with the parameters "
                              + ", ".join(need) + " (missing: " + ", ".join(missing) + ")")
        p = np.asarray(params.as_array(), dtype=float)
        cfg, p0 = self._config_array(plant, p, roles, rate)
        config = np.concatenate([cfg, p, p0, *roles[3:], np.ravel(P),   # roles[3:]: hold, act
                                 np.array(plant.state.target, float),
                                 np.array(plant.state.angles, float)])
        self._bind((ik.prepare, ik.reset, step_face(plant)), config, ik.N_MEM, sv.S_MODE,
                   metrics={"t_pump_end": sv.S_T_PUMP_END, "maneuvers": sv.S_MANEUVERS,
                            "drains": sv.S_DRAINS, "missed": sv.S_N_MISSED})

    def _config_array(self, plant, p, roles, rate):
        """(cfg, p0): the configuration block (the shared slots, then the chain's) and p0, the
        model without the passive link's mass and inertia; ``e_top`` E_nT, the passive link's
        energy over link k upright, the held coordinates at their targets, at rest (G5)."""
        s = self.settings_
        k, n, th0, hold, _ = roles
        fields = plant.param_fields
        p0 = p.copy()
        link_n = n - th0 + 1
        # and without the passive joint's rotor, where the plant has one: it turns with that
        # joint, so with link k held its kinetic energy is the passive pendulum's (J = M_nn = I_n
        # + m_n·d_n² + Ir_n·gr_n²), and E_n without it is not conserved over a frictionless coast
        for name in (f"m{link_n}", f"I{link_n}", f"Ir{link_n}"):
            if name in fields:
                p0[fields.index(name)] = 0.0
        top = np.zeros(plant.n_state)
        top[0::2] = hold
        top[2 * k] = ik.HALF_PI - sum(top[2 * j] for j in range(th0, k))
        kern = plant.k
        e_up = sum(kern.energy(tuple(p), tuple(top))) - sum(kern.energy(tuple(p0), tuple(top)))
        self.e_top = e_up = float(e_up)
        cfg = np.zeros(ik.N_CFG)
        s.fill_shared(cfg, self.k3, 1.0 / rate, e_up)
        get = dict(zip(plant.param_fields, p, strict=True))
        cfg[ik.C_NQ], cfg[ik.C_K], cfg[ik.C_N], cfg[ik.C_TH0] = n + 1, k, n, th0
        cfg[ik.C_LK], cfg[ik.C_DN] = get[f"l{k - th0 + 1}"], get[f"d{n - th0 + 1}"]
        cfg[ik.C_MN], cfg[ik.C_G], cfg[ik.C_ET_UP] = get[f"m{n - th0 + 1}"], get["g"], e_up
        cfg[ik.C_W_HOLD], cfg[ik.C_A_HOLD_MAX] = s.approach_w_hold, s.approach_a_hold_max
        cfg[ik.C_HOLD_TOL], cfg[ik.C_HOLDD_TOL] = s.hold_tol, s.holdd_tol
        cfg[ik.C_NS], cfg[ik.C_NI], cfg[ik.C_NP] = plant.n_state, plant.n_input, len(p)
        cfg[sv.C_BRAKE_DECEL], cfg[ik.C_SLEW], cfg[ik.C_RATE_FILTER] = s.brake_decel, s.slew, s.rate_filter
        cfg[ik.C_FC_N], cfg[ik.C_FV_N] = s.friction_passive
        cfg[ik.C_PROFILE], cfg[ik.C_PROFILE_T] = ik.PROFILES.index(s.profile), s.profile_time
        cfg[ik.C_RESWING_PROFILE] = ik.PROFILES.index(s.reswing_profile)
        umax = np.full(plant.n_input, math.inf) if s.u_max is None else np.asarray(s.u_max, float)
        if umax.shape != (plant.n_input,) or np.any(np.isnan(umax)) or np.any(umax <= 0):
            raise field_error(ConfigError, "u_max", list(np.atleast_1d(umax)),
                              f"{plant.n_input} numbers > 0 (inf for none), one per input")
        cfg[ik.C_U0_MAX:ik.C_U0_MAX + plant.n_input] = umax
        cfg[ik.C_U0_MAX + plant.n_input:ik.C_U2_MAX + 1] = math.inf
        return cfg, p0

    def settings(self) -> dict:
        return {"type": "impulse_swing", "e_top": self.e_top, "k3": self.k3}


def make(plant, params=None, control_rate=1000.0, **settings):
    """The registry's ``impulse``: :class:`ImpulseSwing`, then the LQR catch (discrete at the
    control rate) through :class:`~dipc.controllers.switch.Switch`."""
    from .lqr import LQR
    from .switch import Switch

    s = ImpulseSettings(**settings)
    params = plant.params if params is None else params
    catch = LQR(plant, params, *catch_weights(plant, s.q, s.r), control_rate=control_rate)
    swing = ImpulseSwing(plant, params, s, control_rate, catch.P)
    return Switch(swing, catch, enter=s.catch_level, leave=s.lost_level)
