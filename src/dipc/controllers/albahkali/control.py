"""Control laws of Sec. IV–V and the supervisor that switches them.

* :func:`case1_inputs` — Case I (drive): cart held by (23), link 1 driven so that (21) holds,
  by a direct solve; :func:`case1_inputs_closed` is the closed form (29)–(30), N4 corrected.
* :func:`case2_inputs` — Case II (brake and hold): (23) and (31); closed form (32)–(33).
* :func:`lqr_design` — LQR on the linearization about (0, 0, π/2, 0, 0, 0), continuous or
  discrete (ZOH at the control rate), with SciPy's Riccati solvers.
* :class:`SwingUpController` — the algorithm of Sec. V as an explicit state machine
  (approach → pump → coast → balance), whose whole memory is an array you can inspect and reset.

Every controller is an object with ``reset()``, ``__call__(t, measured_state) -> (u1, u2)``,
``mode_code`` (int) and ``mode_names``; the simulator records each mode switch as an event.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass

import numpy as np

from dipc.controllers import _supervisor as sv
from dipc.controllers._swing_base import (
    SwingSettings,
    _real,
    check_flags,
    check_pairs,
    check_positive,
    need,
)
from dipc.controllers.basic import Constant
from dipc.controllers.lqr import LQR, diagonals, discretize_zoh, riccati_gain
from dipc.core.registry import plant as registered_plant
from dipc.core.settings import setting, values_of
from dipc.errors import ConfigError, DipcError, ParameterError, StateError, field_error
from dipc.model import UPRIGHT, check_state, linearize
from dipc.params import PAPER, PARAM_FIELDS, Params

from . import _core as cc

MODE_NAMES = cc.MODE_NAMES

#: Default LQR weights (Bryson's rule): the largest acceptable excursion of each state during
#: the catch — 0.3 m of cart, 1 m/s, 0.2 rad on each angle, 2 rad/s, 5 rad/s of link 2 — and
#: inputs of 25 N and 6 N·m, the order of the paper's peaks.
DEFAULT_Q = (1 / 0.3**2, 1 / 1.0**2, 1 / 0.2**2, 1 / 2.0**2, 1 / 0.2**2, 1 / 5.0**2)
DEFAULT_R = (1 / 25.0**2, 1 / 6.0**2)


def _pp(params: Params) -> np.ndarray:
    if not isinstance(params, Params):
        raise field_error(ConfigError, "params", type(params).__name__, "a dipc.Params")
    return params.as_array()


def case1_accelerations(params: Params, state, k1: float = 1.0, k2: float = 1.0):
    """(ẍ, θ̈1) prescribed by Case I: (23) and (21) with the passive row of (1) (ERRATA 9)."""
    return cc.case1_accelerations(_pp(params), float(k1), float(k2), *check_state(state))


def case1_inputs(params: Params, state, k1: float = 1.0, k2: float = 1.0) -> tuple[float, float]:
    """(u1b, u2c) of Case I, eq. (21)+(23), by a direct solve (no division by a¹²)."""
    return cc.case1_inputs(_pp(params), float(k1), float(k2), *check_state(state))


def case1_inputs_closed(params: Params, state, k1: float = 1.0, k2: float = 1.0,
                        printed_n4: bool = False) -> tuple[float, float]:
    """(u1b, u2c) of Case I by the closed forms (29)–(30) with N4 corrected (ERRATA 4).

    ``printed_n4=True`` evaluates the misprinted N4 (kept so a test can show it is wrong).
    """
    return cc.case1_inputs_closed(_pp(params), float(k1), float(k2), *check_state(state),
                                  bool(printed_n4))


def case2_inputs(params: Params, state, k2: float = 1.0, k3: float = 1000.0) -> tuple[float, float]:
    """(u1b, u2b) of Case II, eq. (23)+(31): cart and link 1 brake exponentially, direct solve."""
    return cc.case2_inputs(_pp(params), float(k2), float(k3), *check_state(state))


def case2_inputs_closed(params: Params, state, k2: float = 1.0,
                        k3: float = 1000.0) -> tuple[float, float]:
    """(u1b, u2b) of Case II by the closed forms (32)–(33)."""
    return cc.case2_inputs_closed(_pp(params), float(k2), float(k3), *check_state(state))


def lqr_design(params: Params, q=DEFAULT_Q, r=DEFAULT_R, control_rate: float | None = 1000.0):
    """LQR about the upright (Sec. V step 1b): returns (K 2×6, P 6×6) with u = −K·e.

    ``control_rate`` in Hz gives the discrete design for the sampled controller (ZOH model,
    ``scipy.linalg.solve_discrete_are``); ``None`` the continuous design
    (``scipy.linalg.solve_continuous_are``). P defines the cost-to-go V(e) = eᵀ·P·e.

    Degenerate parameters (``m0 = 1e300`` and the like), for which no finite gain exists, raise
    one :class:`~dipc.ParameterError` naming the likely field, with SciPy's warnings silenced.
    """
    qm, rm = map(np.diag, diagonals(q, r, 6, 2, ("lqr_q", "lqr_r")))
    control_rate = None if control_rate is None else _rate(control_rate)
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        try:
            # the DIPC's analytic linearization, the generic (continuous or ZOH) Riccati design
            k, p = riccati_gain(*linearize(params, UPRIGHT), qm, rm, control_rate)
        except DipcError:
            raise
        except (np.linalg.LinAlgError, ValueError, ZeroDivisionError, OverflowError) as exc:
            raise _design_failed(params, str(exc).rstrip(".")) from None
    if not (np.all(np.isfinite(k)) and np.all(np.isfinite(p))):
        raise _design_failed(params, "the gain is not finite")
    return np.ascontiguousarray(k), np.ascontiguousarray(p)


def _design_failed(params: Params, why: str) -> DipcError:
    """The LQR has no finite design: name the parameter furthest (in ratio) from the paper's."""
    ratios = {f: abs(math.log10(getattr(params, f) / getattr(PAPER, f))) for f in PARAM_FIELDS
              if getattr(params, f) > 0 and getattr(PAPER, f) > 0}
    worst = max(ratios, key=ratios.get)
    what = f"no LQR about the upright can be designed with these parameters ({why})"
    if ratios[worst] >= 3:
        value, ref = getattr(params, worst), getattr(PAPER, worst)
        return field_error(ParameterError, worst, value,
                           f"of a physical size: {what}; it is {value / ref:.3g} times the "
                           f"paper's {ref:g}, the furthest of all parameters")
    return ParameterError(f"params: {what}; check the parameters and lqr_q, lqr_r")


def closed_loop_poles(params: Params, K: np.ndarray, control_rate: float | None = 1000.0):
    """Poles of the linearized loop: continuous eigenvalues (or discrete ones for a rate)."""
    a, b = linearize(params, UPRIGHT)
    if control_rate is None:
        return np.linalg.eigvals(a - b @ K)
    ad, bd = discretize_zoh(a, b, 1.0 / control_rate)
    return np.linalg.eigvals(ad - bd @ K)


def _delay_factor(delay: int) -> float:
    """Largest stable k3/f of the sampled brake with ``delay`` samples of measurement delay.

    θ̇1[k+1] = θ̇1[k] − (k3/f)·θ̇1[k−d] has the characteristic polynomial z^(d+1) − z^d + k3/f,
    whose roots stay inside the unit circle while k3/f < 2·sin(π/(2(2d+1))) (2, 1, 0.618, …).
    """
    return 2.0 * math.sin(math.pi / (2.0 * (2 * int(delay) + 1)))


def max_safe_k3(control_rate: float, delay: int = 0) -> float:
    """Largest brake gain k3 [1/s] for a control rate [Hz] and a measurement delay [samples].

    Without delay the sampled brake scales θ̇1 by (1 − k3/f) per sample: k3 ≤ f keeps it from
    alternating in sign (it diverges beyond 2f). With d ≥ 1 samples of delay the brake must stay
    below the stability limit f·2·sin(π/(2(2d+1))) (f for d = 1, 0.618·f for d = 2, …).
    """
    f = float(control_rate)
    return f if int(delay) == 0 else f * _delay_factor(delay)


def min_safe_control_rate(k3: float, k2: float = 0.0, delay: int = 0) -> float:
    """Smallest safe control rate [Hz] for brake gains k3 (and k2) and a delay [samples]."""
    k = float(max(k3, k2))
    return k if int(delay) == 0 else k / _delay_factor(delay)


@dataclass(frozen=True)
class SwingUpConfig(SwingSettings):
    """Every setting of the swing-up supervisor, with the paper's values where it gives them.

    Paper (Sec. VI): ``k1 = k2 = 1``, ``k3 = 1000``, ``alpha = 0.2``. Everything else is a
    choice the paper leaves open; each is explained in ``docs/decisions.md``. The fields it
    shares with ``impulse`` are declared once (:class:`~dipc.controllers._swing_base.SwingSettings`);
    here the cart's approach and tolerances, the actuator limits, the LQR and the friction.

    Angles in rad, rates in rad/s, energies in J, times in s.
    """

    k3: float = setting(1000.0, "1/s", "brake gain of link 1, θ̈1 = −k3·θ̇1 (31)")
    approach_wx: float = setting(4.0, "1/s", "approach: natural frequency of the cart")
    approach_ax_max: float = setting(5.0, "m/s²", "approach: clip of the cart's acceleration")
    x_tol: float = setting(1e-3, "m", "the cart counts as home within x_tol")
    xd_tol: float = setting(1e-2, "m/s", "and at rest below xd_tol")
    #: actuator limits the controller knows [N], [N·m]: it keeps the cart's law when u2
    #: saturates and link 1's when u1 does (the simulator's SimConfig limits the plant)
    u1_max: float = math.inf
    u2_max: float = math.inf
    #: one weight per state entry / per input (the study axes lqr_q_x …, lqr_r_u1 …)
    lqr_q: tuple = dataclasses.field(default=DEFAULT_Q, metadata={"per": "state", "fill": 0.0})
    lqr_r: tuple = dataclasses.field(default=DEFAULT_R, metadata={"per": "input", "fill": 1.0})
    #: "discrete" (ZOH design at the control rate) or "continuous"
    lqr_design: str = "discrete"
    #: friction the controller knows and compensates (the rig's, dipc.rig): (Coulomb [N],
    #: viscous [N·s/m]) of the cart and (Coulomb [N·m], viscous [N·m·s/rad]) of joint 1, added
    #: to the inputs as the friction of the measured velocities (not in the paper)
    friction_cart: tuple = (0.0, 0.0)
    friction_joint1: tuple = (0.0, 0.0)
    #: end the approach into the brake once the cart is home and link 1 at its target, at any
    #: rate of link 1 that the brake's stop keeps inside the interval (False: the paper's
    #: algorithm, which waits for link 1 at rest). On a model that is off, the approach's gentle
    #: law cannot hold link 1 still against a fast-spinning link 2; the brake (k3) can
    approach_brake: bool = False
    #: friction of the passive joint 2 the controller knows (Coulomb [N·m], viscous
    #: [N·m·s/rad]): no actuator can compensate it, so the energy it takes over the coast to the
    #: top is added to the energy target (docs/real-data.md; not in the paper)
    friction_joint2: tuple = (0.0, 0.0)
    #: the catch when joint 2 sticks (not in the paper; docs/real-data.md): while link 2 is
    #: within lock_angle of link 1 and |θ̇2| < lock_rate, the balance is the LQR of the locked
    #: plant (link 2 rigid on link 1; controllers/albahkali/locked.py), else the full LQR.
    #: 0: the full LQR always
    lock_angle: float = setting(0.0, "rad", "balance: the locked plant's LQR within this θ2")
    lock_rate: float = setting(1.0, "rad/s", "balance: ... and below this |θ̇2|")
    #: the locked design's weight on the joint-2 torque that holds link 2, (τ2/lock_torque)²,
    #: and the factor on the cart's two weights of lqr_q (controllers/albahkali/locked.py)
    lock_torque: float = setting(0.1, "N·m", "the locked LQR weighs (τ2/lock_torque)²")
    lock_cart: float = setting(3.0, "", "the locked LQR's factor on the cart's weights")
    #: while locked with |θ2| > lock_align, push link 2 back to link 1 (a slip the joint's
    #: known Coulomb friction, friction_joint2, cannot hold); 0: no push
    lock_align: float = setting(0.0, "rad", "the locked catch aligns link 2 beyond this θ2")
    #: the push, once begun, goes on until |θ2| < lock_release (hysteresis: a push that ends
    #: at lock_align chatters there while the joint creeps out); 0: it ends at lock_align
    lock_release: float = setting(0.0, "rad", "the alignment, once begun, ends below this θ2")
    #: outside the push, the locked catch's inputs keep the joint-2 torque it needs within
    #: lock_hold·c (moved along its gradient), so that link 2 stays stuck; 0: not limited
    lock_hold: float = setting(0.0, "", "the locked catch keeps its joint-2 torque within this·c")
    #: while the locked LQR asks joint 2 for more than lock_hold·c (it would not hold), the
    #: locked LQR designed with (τ2/lock_bound_torque)² and lock_bound_cart × the cart's
    #: weights instead, which asks it for less (docs/real-data.md, "The drive's kick");
    #: 0: none
    lock_bound_torque: float = setting(0.0, "N·m", "the locked LQR's torque weight where the hold binds")
    lock_bound_cart: float = setting(10.0, "", "... and its factor on the cart's weights")
    #: in a drive or drain (Case I) while link 2 is still, link 1's acceleration is raised until
    #: a stuck link 2 would need drive_kick·c of joint 2 (c the Coulomb level of
    #: friction_joint2): link 2 breaks loose instead of turning with link 1 (docs/real-data.md,
    #: "The drive's kick"); 0: the paper's drive (21)
    drive_kick: float = setting(0.0, "", "Case I asks a still link 2's joint for drive_kick·c")
    #: the locked catch only for a joint that holds link 2 over a band of at least lock_band
    #: about upright: asin(c/(m2·g·d2)) ≥ lock_band (c of friction_joint2, the model's m2, d2,
    #: g); on a narrower band the full LQR catches (docs/real-data.md); 0: whenever lock_angle > 0
    lock_band: float = setting(0.0, "rad", "the locked catch only where asin(c/(m2·g·d2)) ≥ this")

    def __post_init__(self) -> None:
        super().__post_init__()
        check_positive(self, ("k3", "approach_wx", "approach_ax_max", "x_tol", "xd_tol"))
        check_positive(self, ("u1_max", "u2_max"), inf="inf for no limit")
        check_flags(self, ("approach_brake",))
        check_positive(self, ("lock_angle", "lock_rate", "lock_align", "lock_release", "lock_hold"),
                       or_zero=True)
        check_positive(self, ("lock_torque", "lock_cart", "lock_bound_cart"))
        check_positive(self, ("lock_bound_torque",), or_zero=True)
        need(self, "lock_bound_torque", self.lock_bound_torque == 0 or self.lock_hold > 0,
             "0 unless lock_hold > 0 (it acts where the hold binds)")
        band, k = self.lock_band, self.drive_kick
        need(self, "lock_band", _real(band) and 0 <= band <= 0.5 * math.pi,
             "a number in [0, π/2] rad")
        need(self, "drive_kick", _real(k) and (k == 0 or 1 <= k <= 10),
             "0 (off) or a number in [1, 10]")
        check_pairs(self, ("friction_cart", "friction_joint1", "friction_joint2"),
                    "two finite numbers ≥ 0 (Coulomb, viscous)")
        need(self, "lqr_design", self.lqr_design in ("discrete", "continuous"),
             "'discrete' or 'continuous'")
        diagonals(self.lqr_q, self.lqr_r, 6, 2, ("lqr_q", "lqr_r"))

    def as_dict(self) -> dict:
        # a shallow dict, the tuples as lists (every field is a number, a string or a tuple of
        # numbers): dataclasses.asdict deep-copies, and simulate records this every run
        return values_of(self)


def _rate(control_rate) -> float:
    """A control rate [Hz] as a float: a finite number > 0 (a string is refused, not converted)."""
    if isinstance(control_rate, (bool, str, bytes)):
        raise field_error(ConfigError, "control_rate", control_rate, "a number of Hz (not a string)")
    try:
        f = float(control_rate)
    except (TypeError, ValueError):
        raise field_error(ConfigError, "control_rate", control_rate, "a number of Hz") from None
    if not math.isfinite(f) or f <= 0:
        raise field_error(ConfigError, "control_rate", control_rate, "a finite number of Hz > 0")
    return f


def check_control_rate(config: SwingUpConfig, control_rate: float, delay: int = 0) -> float:
    """Refuse a control rate (with a measurement delay of ``delay`` samples) at which the sampled
    brakes (23), (31) would alternate or diverge; returns the rate as a float."""
    f = _rate(control_rate)
    k = max(config.k3, config.k2)
    if int(delay) == 0:
        if k > f * (1 + 1e-12):
            raise field_error(
                ConfigError, "control_rate", control_rate,
                f"≥ {k:g} Hz for k3 = {config.k3:g}: sampled every 1/f, the brake "
                f"θ̈1 = −k3·θ̇1 scales θ̇1 by (1 − k3/f) per sample, which alternates in sign for "
                f"k3/f > 1 and diverges for k3/f > 2 (lower k3 or raise the rate)")
    elif k >= f * _delay_factor(delay):
        raise field_error(
            ConfigError, "control_rate", control_rate,
            f"> {min_safe_control_rate(config.k3, config.k2, delay):g} Hz for k3 = {config.k3:g} "
            f"with a delay of {int(delay)} sample(s): the delayed brake "
            f"θ̇1[k+1] = θ̇1[k] − (k3/f)·θ̇1[k−{int(delay)}] is unstable unless k3/f < "
            f"{_delay_factor(delay):.4g} (lower k3 below {max_safe_k3(f, delay):g} or raise the rate)")
    return f


class SupervisorView:
    """Read-only views of a supervisor memory array ``self.memory`` (shared by the controllers
    that run :func:`dipc._control_core.supervisor_step`)."""

    mode_names = MODE_NAMES
    memory: np.ndarray

    @property
    def mode_code(self) -> int:
        return int(self.memory[cc.S_MODE])

    @property
    def mode(self) -> str:
        code = self.mode_code
        return "init" if code < 0 else MODE_NAMES[code]

    @property
    def maneuvers(self) -> int:
        return int(self.memory[cc.S_MANEUVERS])


class SwingUpController(SupervisorView):
    """The swing-up and balance algorithm of Sec. V as an explicit state machine.

    Modes: ``approach`` (step 2) → ``hold`` / ``drive_ccw`` / ``drive_cw`` / ``brake`` (step 3a,
    the pump; ``drain_ccw`` / ``drain_cw`` remove energy when E2 > E2T) → ``coast`` (step 3b:
    link 1 and cart held, link 2 rising) → ``balance`` (step 4, LQR). When the LQR loses the
    pendulum the supervisor starts over from ``approach``.

    ``params`` is the model the controller believes (it may differ from the simulated plant).
    The controller's whole memory is :attr:`memory` (a float array); :meth:`reset` clears it.
    """

    def __init__(self, params: Params, config: SwingUpConfig | None = None,
                 control_rate: float = 1000.0):
        self.params = params
        self.config = SwingUpConfig() if config is None else config
        if not isinstance(self.config, SwingUpConfig):
            raise field_error(ConfigError, "config", type(config).__name__, "a SwingUpConfig")
        self.control_rate = check_control_rate(self.config, control_rate)
        self._p = _pp(params)
        rate = self.control_rate if self.config.lqr_design == "discrete" else None
        self.K, self.P = lqr_design(params, self.config.lqr_q, self.config.lqr_r, rate)
        self.cfg = self._config_array(rate)
        self.memory = np.empty(cc.N_STATE)
        self.reset()

    def _config_array(self, rate: float | None) -> np.ndarray:
        c, p = self.config, self.params
        a = np.zeros(cc.N_CFG)
        c.fill_shared(a, c.k3, 1.0 / self.control_rate, p.E2T)
        a[cc.C_E2T], a[cc.C_V_LOST] = p.E2T, c.lost_level
        a[cc.C_WX], a[cc.C_AX_MAX] = c.approach_wx, c.approach_ax_max
        a[cc.C_X_TOL], a[cc.C_XD_TOL] = c.x_tol, c.xd_tol
        a[cc.C_U1_MAX], a[cc.C_U2_MAX] = c.u1_max, c.u2_max
        a[cc.C_FC_X], a[cc.C_FV_X] = c.friction_cart
        a[cc.C_FC_1], a[cc.C_FV_1] = c.friction_joint1
        a[sv.C_APPROACH_BRAKE] = 1.0 if c.approach_brake else 0.0
        a[cc.C_FC_2], a[cc.C_FV_2] = c.friction_joint2
        a[cc.C_KICK] = c.drive_kick
        # the locked catch only where joint 2 holds link 2 over ±lock_band (the field's comment)
        if c.lock_angle > 0 and (math.asin(min(1.0, c.friction_joint2[0] / (p.m2 * p.g * p.d2)))
                                 >= c.lock_band):
            from .locked import lock_shift, locked_design

            a[cc.C_LOCK_ANGLE], a[cc.C_LOCK_RATE] = c.lock_angle, c.lock_rate
            a[cc.C_LOCK_SHIFT] = lock_shift(p)
            a[cc.C_ALIGN], a[cc.C_RELEASE] = c.lock_align, c.lock_release
            a[cc.C_HOLD] = c.lock_hold
            a[cc.C_KL:cc.C_KL + 8] = locked_design(p, c.lqr_q, c.lqr_r, rate,
                                                   c.lock_torque, c.lock_cart).ravel()
            if c.lock_bound_torque > 0:
                a[cc.C_KB:cc.C_KB + 8] = locked_design(p, c.lqr_q, c.lqr_r, rate,
                                                       c.lock_bound_torque, c.lock_bound_cart).ravel()
        return a

    def reset(self) -> None:
        """Forget everything: the next call starts from mode selection."""
        cc.reset_memory(self.cfg, self.memory)

    def __call__(self, t: float, measured) -> tuple[float, float]:
        return cc.supervisor_step(self._p, self.cfg, self.K, self.P, self.memory,
                                  *_call_args(t, measured))

    def cost_to_go(self, state) -> float:
        return float(cc.cost_to_go(self.P, *check_state(state)))

    def compiled(self):
        """The supervisor's kernels for the one compiled closed loop (:mod:`dipc.loop`); the
        loop runs on this controller's own memory, so its mode and counters follow the run."""
        from ._compiled import compiled_supervisor

        got = getattr(self, "_compiled", None)
        if got is None or got.memory is not self.memory:  # packed once per controller
            got = self._compiled = compiled_supervisor(self._p, self.cfg, self.K, self.P,
                                                       self.memory)
        return got

    def settings(self) -> dict:
        return {"type": "SwingUpController", "control_rate": self.control_rate,
                **self.config.as_dict(), "K": self.K.tolist()}


class LQRController(LQR):
    """Plain LQR u = −K·e about the upright (one mode, ``balance``): the registry's ``lqr``
    (:class:`dipc.controllers.lqr.LQR`) on the DIPC, with the paper's weights and its gain from
    :func:`lqr_design` (the DIPC's analytic linearization, Sec. V step 1b), so the gain is 0.1's
    bit for bit; the DIPC's settings names, and the measurement checked as 0.1 checked it."""

    def __init__(self, params: Params, q=DEFAULT_Q, r=DEFAULT_R, control_rate: float | None = 1000.0):
        super().__init__(registered_plant("dipc"), params, q, r, control_rate=control_rate,
                         gain=lqr_design(params, q, r, control_rate))

    def __call__(self, t, measured):
        return super().__call__(t, _call_args(t, measured)[1:])

    def settings(self) -> dict:
        return {"type": "LQRController", "lqr_q": self.q.tolist(), "lqr_r": self.r.tolist(),
                "control_rate": self.control_rate, "K": self.K.tolist()}


def _call_args(t, measured) -> tuple:
    """(t, x, ẋ, θ1, θ̇1, θ2, θ̇2) as floats of a controller call, or one line: the time a
    finite number of seconds, the measurement six finite numbers (5 numbers raised an
    IndexError, a NaN gave NaN inputs)."""
    if type(measured) is np.ndarray and measured.shape == (6,) and measured.dtype == np.float64 \
            and type(t) is float:
        v = measured.tolist()
        if math.isfinite(t + sum(v)):   # (a sum that overflows is checked one by one below)
            return (t, *v)
    if isinstance(t, bool) or not isinstance(t, (int, float, np.floating, np.integer)) \
            or not math.isfinite(t):
        raise field_error(StateError, "t", t, "a finite number of seconds")
    try:
        kind = np.asarray(measured).dtype.kind
    except (TypeError, ValueError):
        kind = "O"
    if kind not in "fiu" or (isinstance(measured, (list, tuple)) and any(
            isinstance(v, (bool, np.bool_)) for v in measured)):
        raise field_error(StateError, "measured", measured, "6 numbers (x, ẋ, θ1, θ̇1, θ2, θ̇2)")
    return (float(t), *check_state(measured, "measured").tolist())


class BrakeController:
    """Case II alone (eq. (23) and (31)): brake the cart and link 1 and hold them, every sample.

    No rate check (unlike :class:`SwingUpController`), so the sampled brake's limits can be
    explored: at f < k3 it alternates, at f < k3/2 it diverges (see :func:`max_safe_k3`).
    """

    mode_names = ("brake",)
    mode_code = 0

    def __init__(self, params: Params, k2: float = 1.0, k3: float = 1000.0):
        self._p = _pp(params)
        self.k2, self.k3 = float(k2), float(k3)

    def reset(self) -> None:
        pass

    def __call__(self, t, measured):
        return cc.case2_inputs(self._p, self.k2, self.k3, *_call_args(t, measured)[1:])

    def settings(self) -> dict:
        return {"type": "BrakeController", "k2": self.k2, "k3": self.k3}


class ConstantInput(Constant):
    """Open loop: the same (u1, u2) at every sample (``(0, 0)`` is the passive plant): the
    registry's ``constant`` on the DIPC, under its 0.1 name and settings."""

    def __init__(self, u1: float = 0.0, u2: float = 0.0):
        super().__init__(registered_plant("dipc"), u=(float(u1), float(u2)))

    def settings(self) -> dict:
        return {"type": "ConstantInput", "u": self.u.tolist()}
