"""``energy``: an energy-based swing-up of the DIPC — link 1 regulated upright by collocated
partial feedback linearization, link 2 pumped to its upright energy by the cart — handed to the
generic LQR catch through :class:`~dipc.controllers.switch.Switch`.

The design is the two-level energy control of the literature for a pendulum on an actuated
base: Spong's collocated partial feedback linearization ("The swing up control problem for
the Acrobot", IEEE Control Systems 15(1), 1995) makes the actuated coordinates (cart, link 1)
follow commanded accelerations, link 1 is held at upright by a PD on its acceleration, and the
passive link 2 — a pendulum whose pivot (joint 2) the actuated coordinates move — is pumped by
Åström & Furuta's energy law ("Swinging up a pendulum by energy control", Automatica 36(2),
2000): the pivot's acceleration is a saturated feedback of link 2's energy error.

Link 2's energy. φ = θ1 + θ2 the absolute angle of link 2, ω = θ̇1 + θ̇2 its rate. Its energy in
the frame of its pivot, E2 = ½·(I2 + m2·d2²)·ω² + m2·g·d2·sin φ, is the plant's total energy
(its ``energy`` kernel) of the state with the cart and link 1 at rest, link 1 upright and link 2
at (φ, ω), less that of the upright at rest: Ẽ2 = E(0, 0, π/2, 0, φ − π/2, ω) − E_up (0 on
link 2's homoclinic orbit; the controller asks the plant, it derives no energy). In the pivot's
frame the pivot's acceleration a_p is a fictitious force −m2·a_p at link 2's centre of mass,
so dE2/dt = m2·d2·ω·(sin φ·a_px − cos φ·a_py) (no torque acts at joint 2). With the pivot at
(x + l1·cos θ1, l1·sin θ1), this is

    dE2/dt = m2·d2·ω·(sin φ·ẍ − l1·cos θ2·θ̈1 − l1·sin θ2·θ̇1²).

The law. Commanded accelerations v = (ẍ, θ̈1):

    θ̈1 = −kp_th1·(θ1 − π/2) − kd_th1·θ̇1                      (link 1 regulated, θ1 not wrapped)
    ẍ  = sat_{a_max}(−ke·Ẽ2·ω·sin φ) − kp_x·x − kd_x·ẋ          (pump link 2; bring the cart back)

and u from the plant's inverse dynamics (:func:`dipc._physics.actuated_inputs_trig`: the
passive row eliminated, so ẍ and θ̈1 are exactly the commanded ones). With link 1 at rest at
upright (where the PD keeps it: θ̈1 = 0 there) and no cart terms (kp_x = kd_x = 0),

    d(½·Ẽ2²)/dt = −m2·d2·|Ẽ2·ω·sin φ|·|sat(ke·Ẽ2·ω·sin φ)| ≤ 0:

the energy error of link 2 never grows, and falls whenever link 2 moves off its vertical — the
Lyapunov property the tests check. The cart terms and link 1's transient (from a start away
from upright) perturb it, the price of the cart's regulation (Åström & Furuta's remark on the
cart's position). A state with link 1 upright at rest and link 2 hanging straight at rest is
an equilibrium of the law (ω = 0): no start of the benchmark is one.

Modes: ``pump`` (this law), then the Switch's ``balance`` (the LQR, as the paper's supervisor
catches: V_LQR = eᵀPe ≤ ``catch_level``, back to pumping above ``lost_level``).
Memory (:data:`MEMORY`): the mode code and the last ½·Ẽ2².
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .._jit import njit
from .._physics import B0, FAST, actuated_inputs_trig, sincos, trig
from ..core.layout import Layout
from ..core.settings import setting
from ..errors import ConfigError, field_error
from ..params import PARAM_FIELDS
from ..plants import _dipc_kernels as plant_kernels
from ._pump import M_LYAP, M_MODE, MEMORY, PUMP, CompiledPump, reset  # noqa: F401
from ._swing_base import check_levels, check_positive

#: the gains, in their order in the configuration
GAINS = ("ke", "a_max", "kp_x", "kd_x", "kp_th1", "kd_th1")
#: the packed configuration
LAYOUT = Layout(("params", len(PARAM_FIELDS)), ("gains", len(GAINS)), ("e_up", 1))
_P0, _P1 = LAYOUT.span("params")
_G0, _G1 = LAYOUT.span("gains")
_E0 = LAYOUT.offset("e_up")
HALF_PI = 0.5 * math.pi


@njit(**FAST)
def prepare(c):
    """(params, gains, E_up) views of the packed configuration."""
    return c[_P0:_P1], c[_G0:_G1], c[_E0:_E0 + 1]


@njit(**FAST)
def pfl(p, y, xdd, th1dd):
    """The plant's inverse dynamics for commanded (ẍ, θ̈1) = (xdd, th1dd): (u1, u2)."""
    tr = trig(y[2], y[4])
    u1, u2, _ = actuated_inputs_trig(p, tr, y[3], y[5], xdd, th1dd)
    return u1 + p[B0] * y[1], u2


@njit(**FAST)
def link2_energy_error(p, e_up, y):
    """Ẽ2: link 2's energy in its pivot's frame less its upright value (module docstring), from
    the plant's energy of link 2's absolute angle and rate with the cart and link 1 at rest."""
    phi, w = y[2] + y[4], y[3] + y[5]
    kin, pot = plant_kernels.energy(p, (0.0, 0.0, HALF_PI, 0.0, phi - HALF_PI, w))
    return kin + pot - e_up[0]


@njit(**FAST)
def law(p, g, e_up, y):
    """(u1, u2, v1, v2, Ẽ2, ½·Ẽ2²) of the law (module docstring) at the measurement y."""
    x, xd, th1, th1d, th2, th2d = y
    ke, a_max, kpx, kdx, kp1, kd1 = g[0], g[1], g[2], g[3], g[4], g[5]
    et = link2_energy_error(p, e_up, y)
    s_phi = sincos(th1 + th2)[0]
    pump = -ke * et * (th1d + th2d) * s_phi
    pump = min(a_max, max(-a_max, pump))
    v1 = pump - kpx * x - kdx * xd
    v2 = -kp1 * (th1 - HALF_PI) - kd1 * th1d
    u1, u2 = pfl(p, y, v1, v2)
    return u1, u2, v1, v2, et, 0.5 * et * et


@njit(**FAST)
def step(t, y, mem, p, g, e_up):
    """One sample of the pump: the law's inputs; ½·Ẽ2² kept in memory."""
    u1, u2, _, _, _, lyap = law(p, g, e_up, y)
    mem[M_MODE] = PUMP
    mem[M_LYAP] = lyap
    return (u1, u2)


# ---- settings and the Python face ------------------------------------------------------------

@dataclass(frozen=True)
class EnergySettings:
    """The settings of the registry's ``energy`` (the PD gains act on the accelerations).

    The defaults are the pick of the seeded search of ``benchmarks/energy_gains.py`` (its own
    random starts, not the benchmark's; docs/comparison.md)."""

    ke: float = setting(20.0, "m/(s·J·rad)", "pump gain: ẍ_pump = sat(−ke·Ẽ2·ω·sin φ)")
    a_max: float = setting(20.0, "m/s²", "saturation of the pump's cart acceleration")
    kp_x: float = setting(8.0, "1/s²", "cart position gain (on ẍ)")
    kd_x: float = setting(6.0, "1/s", "cart velocity gain (on ẍ)")
    kp_th1: float = setting(400.0, "1/s²", "link-1 position gain to upright (on θ̈1)")
    kd_th1: float = setting(40.0, "1/s", "link-1 velocity gain (on θ̈1)")
    catch_level: float = setting(1.0, "", "the LQR catches at V_LQR = eᵀPe ≤ catch_level")
    lost_level: float = setting(20.0, "", "back to pumping when V_LQR > lost_level")

    def __post_init__(self) -> None:
        check_positive(self, ("ke", "a_max", "kp_th1", "kd_th1"))
        check_positive(self, ("kp_x", "kd_x"), or_zero=True)
        check_levels(self)


class EnergySwing(CompiledPump):
    """The pump alone (one mode, ``pump``); :func:`make` pairs it with the LQR catch.

    ``gains`` the values of :data:`GAINS`, ``e_up`` E_up [J], ``law(measured)`` the (u1, u2,
    v1, v2, Ẽ2, ½·Ẽ2²) at a state (the quantities the module docstring names)."""

    kernels, gain_names, settings_class = (prepare, step, law), GAINS, EnergySettings
    settings_type, energy_name = "energy_pump", "e_up"


def make(plant, params=None, control_rate=1000.0, **settings):
    """The registry's ``energy``: :class:`EnergySwing`, then the LQR catch (the paper's Q, R,
    discrete at the control rate) through :class:`~dipc.controllers.switch.Switch`."""
    from ..control import DEFAULT_Q, DEFAULT_R
    from .lqr import LQR
    from .switch import Switch

    if plant.name != "dipc":
        raise field_error(ConfigError, "controller", "energy", "used on the 'dipc' plant")
    s = EnergySettings(**settings)
    swing = EnergySwing(plant, params, s)
    catch = LQR(plant, params=params, q=DEFAULT_Q, r=DEFAULT_R, control_rate=control_rate)
    return Switch(swing, catch, enter=s.catch_level, leave=s.lost_level)
