"""What a real rig adds to a simulated run: encoders, delays, actuator lag and noise, friction,
a model that is a few per cent off, and the estimator that makes a state of the encoders.

:class:`Rig` is one frozen set of those settings, every one off by default, for any plant
(entries per coordinate follow the plant's coordinates, ``q0, q1, …`` = the even state entries
``(x, θ1, θ2)`` of the DIPC; entries per input its inputs). The one closed loop
(:mod:`dipc.loop`) runs them, in this order every sample k:

1. **sensors**: the plant's state ``delay`` samples ago (the simulator's measurement delay),
   plus its Gaussian noise, each position rounded to its encoder's resolution
   (``encoder_counts``: counts per metre for a prismatic coordinate, per revolution for a
   revolute one; 0: exact). A rig with encoders has no velocity sensors: its velocities come
   from the estimator.
2. **estimator** (``estimator``): ``"exact"`` passes the sensors' state through (velocity
   sensors); ``"difference"`` differentiates the positions, (q_k − q_{k−1})/dt, through a
   first-order low-pass of time constant ``velocity_filter`` [s]; ``"observer"`` predicts the
   state one sample ahead with the controller's model (RK4) and the inputs it sent, then
   corrects it with the measured positions by each coordinate's steady-state Kalman gain
   (:func:`alpha_beta`). With ``predict`` on, the estimate (of the state ``delay`` samples ago)
   is carried forward with the model over the measurement delay and the computation delay,
   with the inputs already sent: the state at the moment the new command will act.
3. **controller**, its command saturated at the actuators' limits.
4. **actuators**: the command acts ``compute_delay`` samples later, through a first-order lag
   of time constant ``actuator_lag`` [s] (or the per-sample response ``actuator_response``, the
   dfki double_pendulum's τ ← τ + k·(τ_des − τ)), plus Gaussian noise ``input_noise_std``.
5. **plant**, with Coulomb and viscous friction at every coordinate (``coulomb``,
   ``viscous``) that the controller's model does not know, and a per-run model error: each
   of the simulated plant's masses, lengths and inertias drawn within ±``model_error`` of the
   model's (``draw_model_error``).

The real-rig issue's profile is the box ``realistic`` (``src/dipc/boxes/realistic.toml``).
"""

from __future__ import annotations

import importlib
import math
import numbers
import warnings
from dataclasses import dataclass, fields

import numpy as np

from .._util.values import check_keys
from ..errors import ConfigError, field_error, prefixed

ESTIMATORS = ("exact", "difference", "observer")

#: the rig configuration array the closed loop reads (``dipc.loop._estimator``): header slots
RC_ON, RC_EST, RC_PREDICT, RC_DM, RC_DC, RC_LP, RC_DT, RC_LAG, RC_FRICTION, RC_QUANT, \
    RC_SUB = range(11)
RC_HEAD = 11

#: the σ [m or rad] the observer assumes for a position measured without an encoder model
EXACT_POSITION_STD = 1e-6

#: parameters a model error may change: masses, lengths, centres of mass, inertias (not g,
#: not the cart's viscous friction b0, which is the friction's business)
_ERROR_PREFIXES = ("m", "l", "d", "I")


def _nonneg(name, v, rule="a number ≥ 0"):
    if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v) or v < 0:
        raise field_error(ConfigError, name, v, rule)
    return float(v)


def _vector(name, v, rule):
    vals = list(v) if isinstance(v, (list, tuple, np.ndarray)) else [v]
    if not vals:
        raise field_error(ConfigError, name, v, rule)
    return tuple(_nonneg(name, x, rule) for x in vals)


@dataclass(frozen=True)
class Rig:
    """The real-rig effects of a run (every one off by default); see the module's text.

    Per coordinate (one value, or one per coordinate of the plant): ``encoder_counts``
    [counts/m or counts/rev], ``coulomb`` [N or N·m], ``viscous`` [N·s/m or N·m·s/rad],
    ``observer_accel_std`` [m/s² or rad/s²: how far the model's accelerations may be off, the
    observer's process noise]. Per input: ``actuator_lag`` [s], ``actuator_response`` [1],
    ``input_noise_std`` [N or N·m]. Scalars: ``compute_delay`` [samples], ``model_error``
    [fraction, e.g. 0.1 for ±10 %], ``estimator`` (one of :data:`ESTIMATORS`),
    ``velocity_filter`` [s], ``predict`` (bool).
    """

    encoder_counts: tuple = (0.0,)
    compute_delay: int = 0
    actuator_lag: tuple = (0.0,)
    actuator_response: tuple = (1.0,)
    input_noise_std: tuple = (0.0,)
    coulomb: tuple = (0.0,)
    viscous: tuple = (0.0,)
    model_error: float = 0.0
    estimator: str = "exact"
    velocity_filter: float = 0.0
    observer_accel_std: tuple = (50.0,)
    predict: bool = False

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        per = "numbers ≥ 0, one, or one per {}"
        for name, each in (("encoder_counts", "coordinate (0: exact)"), ("coulomb", "coordinate"),
                           ("viscous", "coordinate"), ("observer_accel_std", "coordinate"),
                           ("actuator_lag", "input (s; 0: none)"), ("input_noise_std", "input")):
            set_(self, name, _vector(name, getattr(self, name), per.format(each)))
            if name == "observer_accel_std" and any(v <= 0 for v in self.observer_accel_std):
                raise field_error(ConfigError, name, list(self.observer_accel_std),
                                  "numbers > 0, one or one per coordinate")
        resp = _vector("actuator_response", self.actuator_response, "numbers in (0, 2], one or one per input")
        if any(not 0 < v <= 2 for v in resp):
            raise field_error(ConfigError, "actuator_response", list(resp),
                              "numbers in (0, 2], one or one per input (1: none)")
        set_(self, "actuator_response", resp)
        if any(v > 0 for v in self.actuator_lag) and any(v != 1 for v in resp):
            raise field_error(ConfigError, "actuator_response", list(resp),
                              "1 when actuator_lag is set (one model of the actuator, not two)")
        d = self.compute_delay
        if isinstance(d, bool) or not isinstance(d, numbers.Integral) or d < 0:
            raise field_error(ConfigError, "compute_delay", d, "an integer ≥ 0 (control samples)")
        set_(self, "compute_delay", int(d))
        me = _nonneg("model_error", self.model_error, "a fraction in [0, 0.9] (0.1: ±10 %)")
        if me > 0.9:
            raise field_error(ConfigError, "model_error", me, "a fraction in [0, 0.9] (0.1: ±10 %)")
        set_(self, "model_error", me)
        if self.estimator not in ESTIMATORS:
            raise field_error(ConfigError, "estimator", self.estimator, "one of " + ", ".join(ESTIMATORS))
        set_(self, "velocity_filter", _nonneg("velocity_filter", self.velocity_filter,
                                              "a time constant ≥ 0 s (0: none)"))
        if not isinstance(self.predict, (bool, np.bool_)):
            raise field_error(ConfigError, "predict", self.predict, "true or false")
        set_(self, "predict", bool(self.predict))

    @classmethod
    def keys(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    def replace(self, **changes) -> Rig:
        unknown = sorted(set(changes) - set(self.keys()))
        if unknown:
            raise field_error(ConfigError, unknown[0], changes[unknown[0]], "a Rig field: " + ", ".join(self.keys()))
        return Rig(**{**self.as_dict(), **changes})

    @property
    def is_ideal(self) -> bool:
        """Nothing of a rig: the loop runs exactly as without one."""
        return self == Rig()

    def as_dict(self) -> dict:
        return {f.name: (list(v) if isinstance(v := getattr(self, f.name), tuple) else v)
                for f in fields(self)}

    # ---- what the loop reads ------------------------------------------------------------------

    def _per(self, name, k, what):
        v = getattr(self, name)
        if len(v) not in (1, k):
            raise field_error(ConfigError, name, list(v), f"one value or {k}, one per {what}")
        return np.broadcast_to(np.asarray(v, dtype=float), (k,))

    def check_for(self, plant) -> Rig:
        """Sizes checked against ``plant`` (coordinates, inputs)."""
        nq, m = plant.n_state // 2, plant.n_input
        for name in ("encoder_counts", "coulomb", "viscous", "observer_accel_std"):
            self._per(name, nq, "coordinate (" + ", ".join(plant.state.names[0::2]) + ")")
        for name in ("actuator_lag", "actuator_response", "input_noise_std"):
            self._per(name, m, "input (" + ", ".join(plant.inputs.names) + ")")
        if (any(self.coulomb) or any(self.viscous)) and not has_friction(plant.kernels):
            raise field_error(ConfigError, "coulomb", list(self.coulomb), "0: the plant "
                              f"{plant.name!r} has no friction kernels (rk4_step_friction)")
        return self

    def resolutions(self, plant) -> np.ndarray:
        """The encoder step of each coordinate [m or rad] (0: exact)."""
        nq = plant.n_state // 2
        counts = self._per("encoder_counts", nq, "coordinate")
        return np.array([(2.0 * math.pi if angle else 1.0) / c if c > 0 else 0.0
                         for c, angle in zip(counts, plant.state.angles[0::2], strict=True)])

    def config(self, plant, dt: float, substeps: int, delay: int, noise_std=None) -> np.ndarray:
        """The rig configuration array of one run (``RC_*`` header, then the blocks of
        :func:`blocks`). ``noise_std``: the run's measurement noise σ per state entry (the
        observer's measurement σ of a position is that noise and its encoder's rounding
        together)."""
        nq, m = plant.n_state // 2, plant.n_input
        b = blocks(nq, m)
        rc = np.zeros(b["size"])
        res = self.resolutions(plant)
        lag = self._per("actuator_lag", m, "input")
        resp = self._per("actuator_response", m, "input")
        h = dt / substeps
        lag_k = np.ones(m)
        for i in range(m):
            if lag[i] > 0:
                lag_k[i] = 1.0 - math.exp(-h / lag[i])
            elif resp[i] != 1.0:
                if substeps != 1 and resp[i] > 1.0:
                    raise field_error(ConfigError, "actuator_response", list(self.actuator_response),
                                      "≤ 1 when a sample has more than one RK4 substep (an overshooting "
                                      "response is defined per sample)")
                lag_k[i] = 1.0 - (1.0 - resp[i]) ** (1.0 / substeps)
        # (coulomb, viscous) of each coordinate in turn
        fr = np.column_stack((self._per("coulomb", nq, "coordinate"),
                              self._per("viscous", nq, "coordinate"))).ravel()
        est = ESTIMATORS.index(self.estimator)
        lp = 1.0 if self.velocity_filter == 0 else 1.0 - math.exp(-dt / self.velocity_filter)
        # the header after RC_ON, in the RC_* order (flags as 1.0 / 0.0)
        rc[RC_EST:RC_HEAD] = (est, self.predict, delay, self.compute_delay, lp, dt,
                              np.any(lag_k != 1.0), np.any(fr != 0.0), np.any(res > 0), substeps)
        rc[slice(*b["res"])] = res
        # a rounding error's σ (a position without an encoder: known to 1e-6) and the noise
        sig_m = np.where(res > 0, res / math.sqrt(12.0), EXACT_POSITION_STD)
        if noise_std is not None:
            sig_m = np.hypot(sig_m, np.broadcast_to(np.asarray(noise_std, dtype=float),
                                                    (plant.n_state,))[0::2])
        acc = self._per("observer_accel_std", nq, "coordinate")
        for c in range(nq):
            rc[b["alpha"][0] + c], rc[b["beta"][0] + c] = alpha_beta(acc[c] * dt * dt / sig_m[c])
        rc[slice(*b["lag"])] = lag_k
        rc[slice(*b["fric"])] = fr
        # input noise alone needs the rig's path too: the loop adds it to the applied inputs
        # there (it was left out, and a rig of input noise only changed nothing)
        rc[RC_ON] = 1.0 if (est > 0 or self.predict or rc[RC_QUANT] or self.compute_delay
                            or rc[RC_LAG] or rc[RC_FRICTION]
                            or bool(np.any(self.input_noise(plant) > 0.0))) else 0.0
        return rc

    def text(self) -> str:
        """One line naming what of a rig is set."""
        def each(values, scale=1.0):
            return "/".join(f"{v * scale:g}" for v in values)

        parts = [text for on, text in (
            (any(self.encoder_counts), f"encoders {each(self.encoder_counts)}"),
            (self.compute_delay, f"{self.compute_delay} sample(s) of computation delay"),
            (any(self.actuator_lag), f"actuator lag {each(self.actuator_lag, 1e3)} ms"),
            (any(v != 1 for v in self.actuator_response),
             f"actuator response {each(self.actuator_response)}"),
            (any(self.input_noise_std), f"input noise σ {each(self.input_noise_std)}"),
            (any(self.coulomb) or any(self.viscous), "friction"),
            (self.model_error, f"±{self.model_error * 100:g} % model error")) if on]
        parts.append(f"{self.estimator} estimator" + (" with prediction" if self.predict else ""))
        return ", ".join(parts)

    def input_noise(self, plant) -> np.ndarray:
        return self._per("input_noise_std", plant.n_input, "input").astype(float)


def has_friction(plant_kernels: str) -> bool:
    """Whether a plant's kernel module has the rig's friction kernels (``friction_tuple``,
    ``rk4_step_friction``; the shipped plants have them, a plant of one's own may not)."""
    mod = importlib.import_module(plant_kernels)
    return hasattr(mod, "rk4_step_friction") and hasattr(mod, "friction_tuple")


def from_table(t: dict, path: str = "rig") -> Rig:
    """A :class:`Rig` from a scenario's or a box's ``[rig]`` table (every key checked, each
    problem one line naming ``rig.KEY``)."""
    if not isinstance(t, dict):
        raise field_error(ConfigError, path, t, "a table of " + ", ".join(Rig.keys()))
    check_keys(path, t, Rig.keys())
    with prefixed(path + "."):
        return Rig(**t)


def blocks(nq: int, m: int) -> dict:
    """Where each block of the rig configuration starts and ends, for nq coordinates and m inputs."""
    at = RC_HEAD
    out = {}
    for name, k in (("res", nq), ("alpha", nq), ("beta", nq), ("lag", m), ("fric", 2 * nq)):
        out[name] = (at, at + k)
        at += k
    out["size"] = at
    return out


def memory_size(n: int, m: int, delay: int, compute_delay: int) -> int:
    """The estimator's memory (``dipc.loop._estimator``): a flag, the sample count, the
    estimate, the last positions and the ring of the last commands."""
    return 2 + n + n // 2 + (delay + compute_delay + 1) * m


def alpha_beta(tracking_index: float) -> tuple[float, float]:
    """The steady-state Kalman gains (α, β/1) of a position-measured double integrator with white
    acceleration noise, from the tracking index λ = σ_a·dt²/σ_m (Kalata 1984):
    α = −(λ² + 8λ − (λ + 4)·√(λ² + 8λ))/8, β = (λ² + 4λ − λ·√(λ² + 8λ))/4. The correction of
    an innovation e is q += α·e, q̇ += (β/dt)·e."""
    lam = float(tracking_index)
    r = math.sqrt(lam * lam + 8.0 * lam)
    alpha = -(lam * lam + 8.0 * lam - (lam + 4.0) * r) / 8.0
    beta = (lam * lam + 4.0 * lam - lam * r) / 4.0
    return alpha, beta


def draw_model_error(params, fraction: float, rng: np.random.Generator):
    """``params`` with each mass, length, centre of mass and inertia multiplied by a factor drawn
    uniformly from [1 − fraction, 1 + fraction] (the simulated plant of one run)."""
    if fraction == 0:
        return params
    d = params.as_dict()
    names = [k for k in d if k[0] in _ERROR_PREFIXES and k != "b0"]
    f = rng.uniform(1.0 - fraction, 1.0 + fraction, size=len(names))
    with warnings.catch_warnings():   # a drawn plant, not a user's input: no d > l warning
        warnings.simplefilter("ignore")
        return params.replace(**{k: d[k] * float(x) for k, x in zip(names, f, strict=True)})


__all__ = ["Rig", "ESTIMATORS", "alpha_beta", "draw_model_error", "blocks", "memory_size"]
