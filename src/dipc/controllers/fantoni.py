"""``fantoni``: the energy-based swing-up of the pendubot of Fantoni, Lozano & Spong ("Energy
based control of the Pendubot", IEEE Trans. Automatic Control 45(4), 2000), handed to the generic
LQR catch through :class:`~dipc.controllers.switch.Switch`.

The pendubot (M(q)·q̈ + h(q, q̇) = (τ, 0)) is passive from τ to q̇1: with E its total energy
(the plant's ``energy`` kernel), Ė = q̇1·τ. Collocated, the torque sets joint 1's acceleration,
q̈1 = F1 + G1·τ with G1 = M22/det M > 0 and F1 = −(M22·h1 − M12·h2)/det M (the plant's
``mass_bias`` kernel: the passive row eliminated). Fantoni et al. take

    V = ½·kE·Ẽ² + ½·kD·q̇1² + ½·kP·q̃1²,    Ẽ = E − E_top,  q̃1 = θ1 − π/2 (not wrapped),

whose rate is V̇ = q̇1·(kE·Ẽ·τ + kD·q̈1 + kP·q̃1). The torque that makes the bracket −kV·q̇1,

    τ = −(kV·q̇1 + kD·F1 + kP·q̃1) / (kE·Ẽ + kD·G1),

gives V̇ = −kV·q̇1² ≤ 0 (the property the tests check along SciPy's integration of the plant):
link 1 is driven upright and to rest while the total energy goes to the upright's, so link 2
approaches its homoclinic orbit, where the LQR catches it. The denominator stays positive on
every state when kD·min G1 > kE·(E_top − E_bottom) (Ẽ ≥ E_bottom − E_top; G1 depends on θ2
only): :func:`make` checks this on the plant's own M (Fantoni et al.'s condition on kD/kE).
Under a torque limit the applied τ is clipped, and V̇ ≤ 0 holds only while it is not.

Modes: ``pump`` (this law), then the Switch's ``balance`` (V_LQR = eᵀPe ≤ ``catch_level``,
back above ``lost_level``). Memory (:data:`MEMORY`): the mode code and the last V.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._jit import njit
from .._util.scalar import FAST
from ..core.settings import per_input, setting
from ..errors import ConfigError, field_error
from ..plants.generated import pendubot as kern
from ._pump import M_LYAP, M_MODE, MEMORY, PUMP, CompiledPump, reset  # noqa: F401
from ._swing_base import check_levels, check_positive

#: the gains, in their order in the configuration
GAINS = ("k_e", "k_d", "k_p", "k_v")
HALF_PI = 0.5 * math.pi


@njit(**FAST)
def prepare(c):
    """(params, gains, E_top) views of the packed configuration [params, gains, E_top]."""
    n = c.shape[0] - len(GAINS) - 1
    return c[:n], c[n:n + len(GAINS)], c[n + len(GAINS):]


@njit(**FAST)
def law(p, g, e_top, y):
    """(τ, V, Ẽ, F1, G1) of the law (module docstring) at the measurement y."""
    (m00, m01, m11), (h0, h1) = kern.mass_bias(p, y)
    det = m00 * m11 - m01 * m01
    g1 = m11 / det
    f1 = -(m11 * h0 - m01 * h1) / det
    kin, pot = kern.energy(p, y)
    et = kin + pot - e_top[0]
    ke, kd, kp, kv = g[0], g[1], g[2], g[3]
    q1, q1d = y[0] - HALF_PI, y[1]
    tau = -(kv * q1d + kd * f1 + kp * q1) / (ke * et + kd * g1)
    v = 0.5 * (ke * et * et + kd * q1d * q1d + kp * q1 * q1)
    return tau, v, et, f1, g1


@njit(**FAST)
def step(t, y, mem, p, g, e_top):
    """One sample of the pump: the law's torque; V kept in memory."""
    tau, v, _, _, _ = law(p, g, e_top, y)
    mem[M_MODE] = PUMP
    mem[M_LYAP] = v
    return (tau,)


@dataclass(frozen=True)
class FantoniSettings:
    """The settings of ``fantoni``. The defaults are the pick of the seeded search of
    ``benchmarks/fantoni_gains.py`` (its own starts, not the dfki box's; docs/generalization.md)."""

    k_e: float = setting(1.0, "", "weight of the energy error ½·kE·Ẽ² in V (the law depends "
                         "on the gains' ratios only)")
    k_d: float = setting(0.7542, "", "weight of link 1's rate ½·kD·q̇1² in V")
    k_p: float = setting(0.6465, "", "weight of link 1's angle from upright ½·kP·q̃1² in V")
    k_v: float = setting(0.1157, "", "the damping: V̇ = −kV·q̇1²")
    catch_level: float = setting(8.0, "", "the LQR catches at V_LQR = eᵀPe ≤ catch_level")
    lost_level: float = setting(20.0, "", "back to pumping when V_LQR > lost_level")
    r: tuple | None = per_input(1.0, doc="diagonal of the catch LQR's R (−1: the plant's "
                                "default; 3: a soft catch, as the dfki box's impulse)")

    def __post_init__(self) -> None:
        check_positive(self, GAINS)
        check_levels(self)


def denominator_bound(plant, params) -> tuple[float, float]:
    """(min over θ2 of G1 = M22/det M, E_top − E_bottom) of the plant's parameters, from its
    ``mass_bias`` and ``energy`` kernels (G1 depends on θ2 alone; 721 angles of a turn)."""
    p = tuple(float(v) for v in plant.param_array(params))
    ms = [plant.k.mass_bias(p, (0.0, 0.0, float(th2), 0.0))[0]
          for th2 in np.linspace(-math.pi, math.pi, 721)]
    g1 = [m11 / (m00 * m11 - m01 * m01) for m00, m01, m11 in ms]
    top = sum(plant.energy(plant.state.target, params))
    bottom = sum(plant.energy((-HALF_PI, 0.0, 0.0, 0.0), params))
    return float(min(g1)), float(top - bottom)


class FantoniSwing(CompiledPump):
    """The pump alone (one mode, ``pump``); :func:`make` pairs it with the LQR catch.
    ``law(measured)`` the (τ, V, Ẽ, F1, G1) at a state (the quantities the module docstring
    names)."""

    kernels, gain_names, settings_class = (prepare, step, law), GAINS, FantoniSettings
    settings_type, energy_name = "fantoni_pump", "e_top"

    def _check(self, s: FantoniSettings) -> None:
        g1_min, drop = denominator_bound(self.plant, self.params)
        if not s.k_d * g1_min > s.k_e * drop:
            raise field_error(ConfigError, "k_d", s.k_d, f"> k_e·(E_top − E_bottom)/min G1 = "
                              f"{s.k_e * drop / g1_min:.4g} (the law's denominator kE·Ẽ + kD·G1 "
                              "must stay > 0 on every state)")


def make(plant, params=None, control_rate=1000.0, **settings):
    """The registry's ``fantoni``: :class:`FantoniSwing`, then the LQR catch (the plant's
    default Q; R = ``r``, the plant's default where it is −1; discrete at the control rate) through
    :class:`~dipc.controllers.switch.Switch`."""
    from ..core.settings import filled
    from .impulse import catch_weights
    from .lqr import LQR
    from .switch import Switch

    if plant.name != "pendubot":
        raise field_error(ConfigError, "controller", "fantoni", "used on the 'pendubot' plant")
    s = FantoniSettings(**settings)
    catch = LQR(plant, params, *catch_weights(plant, None, filled(s, plant)["r"]),
                control_rate=control_rate)
    return Switch(FantoniSwing(plant, params, s), catch, enter=s.catch_level,
                  leave=s.lost_level)
