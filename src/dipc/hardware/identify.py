"""Identify a plant's base parameters from logs, and design a log that can.

Any shipped chain (:func:`identify_chain`, ``dipc identify LOG [LOG ...] --plant NAME``): the
base parameters of :mod:`dipc.plants.regressor` (first moments and inertias about the joints,
rotor inertia, joint friction) from one or several :class:`dipc.logs.RunLog` (dipc's logs or
DFKI's ``trajectory.csv``), the fit band chosen by cross-validation on the logs, each log's
torque predicted by a fit without it; the result as a parameter file (TOML, or DFKI's
``model_parameters.yml``). docs/real-data.md, "Identification from logs".

The DIPC's encoder log (:func:`identify`, below) has its own path, with SIMEX for the
encoders' quantization and the cart's Coulomb friction; its regressor's base-parameter columns
are the DIPC chain's from the same machinery.

The equations of motion (1)–(4) (b1 as corrected in ERRATA 1), with the cart's friction, are
linear in six *base parameters* once g and l1 are known::

    M  = m0 + m1 + m2            total mass                      [kg]
    a1 = m1·d1 + m2·l1           first moment of link 1 (+ link 2 at joint 2) about joint 1 [kg·m]
    a2 = m2·d2                   first moment of link 2 about joint 2   [kg·m]
    J1 = I1 + m1·d1² + m2·l1²    inertia of link 1 (+ m2 at joint 2) about joint 1 [kg·m²]
    J2 = I2 + m2·d2²             inertia of link 2 about joint 2         [kg·m²]
    b0                           cart viscous friction                   [N·s/m]

plus a cart Coulomb friction ``fc0`` [N] (force −fc0·sign(ẋ); not a :class:`~dipc.params.Params`
field, so reported but not simulated) and, optionally, viscous and Coulomb friction at the
joints (``bj1``, ``fj1`` on θ̇1, ``bj2``, ``fj2`` on θ̇2; reported only, too). With
β = (M, a1, a2, J1, J2, b0, fc0, …) the model reads Y(q, q̇, q̈)·β = τ, τ = (u1, u2, 0): the
third row is the passive joint 2, zero on the right, which still fixes a2 and J2 against the
scale the actuated rows set. The coupling m2·l1·d2 of (3)–(4) is a2·l1 with the prior's
measured l1; these six numbers are all the dynamics can tell apart (m0, m1, m2, d1, d2, I1, I2
enter only through them), so splitting them into a full :class:`Params` takes measured masses
(:meth:`Identification.params`).

The log (CSV, one header line, then one row per sample, SI units)::

    t,x,th1,th2,u1,u2
    0,0,-1.5707963267949,0,0,0
    0.001,0,-1.5707963267949,0,0.0213,0.0107

``t`` [s], strictly increasing and sampled uniformly (every step within 50 % of the median);
``x`` cart position [m]; ``th1`` link 1 from the horizontal [rad] (counter-clockwise, hanging
−π/2); ``th2`` link 2 relative to link 1 [rad] (0 in line); ``u1`` cart force [N] and ``u2``
joint-1 torque [N·m], each the input *applied from this row's t until the next row's* (a
digital controller's zero-order hold: the fit uses the mid-sample value (u[k−1] + u[k])/2).
Angles may wrap (they are unwrapped). Other columns are ignored. This is dipc's log format
(:mod:`dipc.logs`, which reads it) for the ``dipc`` plant without the rates (gzip allowed), but
for the last row's inputs, which must be given. A missing column, a value that is not a finite
number or a t that does not increase is refused with one line naming the column and the line.

How :func:`identify` fits (docs/decisions.md, "Parameter identification"):

* the positions are low-pass filtered with zero phase (4th-order Butterworth forward and
  backward, ``scipy.signal.sosfiltfilt``) at ``cutoff`` (default 40 Hz: above the motion, so
  the filter hardly distorts it) and differentiated by 5-point central differences on the
  median step; the regressor Y is built from them. (Jitter δt of the sample times puts an
  error v·δt into the positions, like encoder noise; a gap is refused);
* both sides of Y·β = τ then go through a second such filter at ``fit_cutoff`` (default
  10 Hz; Gautier's "parallel filter"): the equation is linear in β, so it still holds exactly,
  while the noise that differentiation amplified (which grows like f² in q̈) is removed from
  Y, and the zero-order-hold steps and Coulomb sign steps are smoothed on both sides alike.
  The first and last 4/cutoff + 4/fit_cutoff seconds are dropped (filter edges);
* the three equations are weighted by the inverse of their residual's rms (two passes: the
  first weights each row by the size of its terms under the prior), so that N and N·m rows
  count by their noise, not their units; least squares on the stacked rows;
* the encoder's quantization noise in Y biases least squares towards zero (errors in
  variables: 0.02–0.05 % for :func:`excite`'s log, several % for a log that hardly moves).
  SIMEX removes it: the smoothed positions are quantized once more at the log's own
  resolution (its smallest step), at seeded random offsets, the fit repeated, and the mean
  shift (the bias of one layer of that noise) subtracted;
* standard errors from the sandwich (ΦᵀΦ)⁻¹·S·(ΦᵀΦ)⁻¹ with a Newey–West (Bartlett,
  4·rate/fit_cutoff samples) estimate S of the residual's covariance, because filtered noise
  is correlated across samples (without the lags they come out 1.4–2.9 times smaller on
  :func:`excite`'s logs), and the spread of the SIMEX shifts. Over eight such logs of a rig
  the errors were 0.35–1.2 standard errors rms (tests/test_identify.py checks ≤ 4).

A log that cannot tell a parameter apart (its uncertainty above ``max_rel_se``, 5 %, of its
size, :class:`Identification`) is refused with one line naming the parameters
(:class:`IdentificationError`).

:func:`excite` makes a log for trying it: multisines on u1 and u2 (band 0.2–3 Hz, around the
hanging pendulum's modes at 0.75 and 1.33 Hz for the paper's plant) and a cart PD, simulated
and quantized like encoders (its docstring).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._util import outdir as _outdir
from .._util.values import _toml_value
from ..errors import ConfigError, DipcError, field_error
from ..params import PAPER, PARAM_FIELDS, Params
from ..plants.chain import shipped
from ..plants.regressor import base_parameters as chain_base
from ..plants.regressor import regressor as chain_regressor
from .dfki_files import is_model_file, params_to_model
from .logs import write_csv

#: the columns of an encoder log, in the order written
LOG_COLUMNS = ("t", "x", "th1", "th2", "u1", "u2")
LOG_UNITS = {"t": "s", "x": "m", "th1": "rad", "th2": "rad", "u1": "N", "u2": "N·m"}
#: the largest magnitude of a logged value (a bound far above any rig's, below where the fit's
#: sums of squares overflow)
LOG_LIMIT = 1e12
#: a log whose angles start beyond this [rad] (1.5 turns) is likely in degrees; whose cart
#: goes beyond this [m], in mm
DEGREES_HINT, MM_HINT = 3 * math.pi, 10.0

#: the base parameters Params holds (and the split needs), in the regressor's column order
BASE_NAMES = ("M", "a1", "a2", "J1", "J2", "b0")
#: friction columns that are not Params fields (reported, not simulated)
CART_COULOMB = ("fc0",)
JOINT_FRICTION = ("bj1", "fj1", "bj2", "fj2")
UNITS = {"M": "kg", "a1": "kg·m", "a2": "kg·m", "J1": "kg·m²", "J2": "kg·m²", "b0": "N·s/m",
         "fc0": "N", "bj1": "N·m·s", "fj1": "N·m", "bj2": "N·m·s", "fj2": "N·m"}
DESCRIPTIONS = {"M": "m0 + m1 + m2", "a1": "m1·d1 + m2·l1", "a2": "m2·d2",
                "J1": "I1 + m1·d1² + m2·l1²", "J2": "I2 + m2·d2²", "b0": "cart viscous",
                "fc0": "cart Coulomb", "bj1": "joint 1 viscous", "fj1": "joint 1 Coulomb",
                "bj2": "joint 2 viscous", "fj2": "joint 2 Coulomb"}
#: the prior fields the split keeps
KEPT = ("m1", "m2", "l1", "l2", "g")

DEFAULT_CUTOFF = 40.0
DEFAULT_FIT_CUTOFF = 10.0
SIMEX_SEED = 0
SIMEX_DRAWS = 4
FILTER_ORDER = 4
MAX_REL_SE = 0.05
#: a step of t more than this fraction away from the median step is refused
MAX_JITTER = 0.5
#: an estimated friction below zero by less than this many standard errors is written as 0
FRICTION_ZERO_SE = 3.0

COUNTS_PER_REV = 4096
CART_RESOLUTION = 1e-5
EXCITE_BAND = (0.2, 3.0)
#: the longest excitation run (an hour at 1 kHz: a minute of simulation)
MAX_EXCITE_SAMPLES = 3.6e6
HANGING = (0.0, 0.0, -math.pi / 2, 0.0, 0.0, 0.0)


class IdentificationError(DipcError):
    """A log that cannot be read or cannot identify the parameters, or a split that fails."""


# ---------------------------------------------------------------------------- the model

def base_parameters(params: Params) -> dict[str, float]:
    """The base parameters (M, a1, a2, J1, J2, b0) of a parameter set: the DIPC chain's."""
    return _named(BASE_NAMES, chain_base("dipc").values(params))


def column_names(coulomb: bool = True, joint_friction: bool = False) -> tuple[str, ...]:
    """The regressor's columns: the base parameters, then the optional friction terms."""
    return BASE_NAMES + CART_COULOMB * coulomb + JOINT_FRICTION * joint_friction


def regressor(l1: float, g: float, q, qd, qdd, coulomb: bool = True,
              joint_friction: bool = False) -> np.ndarray:
    """Y(q, q̇, q̈) of eq. (1) with A, B, G of (3)–(4): Y·β = (u1, u2, 0) for β in the order of
    :func:`column_names`.

    ``q``, ``qd``, ``qdd``: arrays (..., 3) of (x, θ1, θ2) and their rates; returns (..., 3, p),
    the rows cart (u1), joint 1 (u2) and joint 2 (0). The base parameters' columns are the
    DIPC chain's (:func:`dipc.plants.regressor.regressor`, from its derivation); the cart's
    Coulomb friction enters the first row as fc0·sign(ẋ) (the force u1 overcomes); joint
    friction the second and third rows with θ̇1 and θ̇2 (θ2 is the relative angle, so joint 2's
    friction does no work on θ1).
    """
    q, qd, qdd = (np.asarray(a, dtype=np.float64) for a in (q, qd, qdd))
    lead = q.shape[:-1]
    Y = chain_regressor(chain_base("dipc"), {"l1": l1, "l2": 0.0, "g": g}, q, qd, qdd)
    Y = Y.reshape(lead + Y.shape[1:])
    xd, t1d, t2d = qd[..., 0], qd[..., 1], qd[..., 2]
    zero = np.zeros_like(xd)
    cols = []
    if coulomb:
        cols.append((np.sign(xd), zero, zero))                                      # fc0
    if joint_friction:
        cols += [(zero, t1d, zero), (zero, np.sign(t1d), zero),                     # bj1, fj1
                 (zero, zero, t2d), (zero, zero, np.sign(t2d))]                     # bj2, fj2
    if not cols:
        return Y
    return np.concatenate([Y, np.stack([np.stack(c, axis=-1) for c in cols], axis=-1)], axis=-1)


# ---------------------------------------------------------------------------- the log

@dataclass(frozen=True)
class Log:
    """An encoder log: sample times and the columns of :data:`LOG_COLUMNS` (SI units)."""

    t: np.ndarray
    x: np.ndarray
    th1: np.ndarray
    th2: np.ndarray
    u1: np.ndarray
    u2: np.ndarray
    source: str = "log"

    def __post_init__(self) -> None:
        for c in LOG_COLUMNS:
            try:
                object.__setattr__(self, c, np.asarray(getattr(self, c), dtype=np.float64))
            except (TypeError, ValueError):
                raise field_error(IdentificationError, c, getattr(self, c),
                                  f"numbers [{LOG_UNITS[c]}]") from None

    def __len__(self) -> int:
        return len(self.t)

    def to_csv(self, path, overwrite: bool = False) -> Path:
        """Write the log as CSV with the header ``t,x,th1,th2,u1,u2`` (17 significant digits),
        whole or not at all; an existing file only with ``overwrite``."""
        data = np.column_stack([getattr(self, c) for c in LOG_COLUMNS]) + 0.0   # no -0
        return write_csv(path, LOG_COLUMNS, data, overwrite, field="log")


def read_log(path) -> Log:
    """Read an encoder log (module docstring: the format) with :func:`dipc.logs.read_log`, the
    one log reader."""
    from ..core.registry import plant
    from . import logs

    try:
        log = logs.read_log(path, plant("dipc"), held_last=True)
    except ConfigError as exc:
        raise IdentificationError(str(exc)) from None
    return Log(log.t, *log.states[:, 0::2].T.copy(), *log.inputs.T.copy(), source=log.source)


def _check_log(log: Log) -> float:
    """The sample step [s] of a log, uniform within MAX_JITTER (else one line)."""
    if not isinstance(log, Log):
        raise field_error(ConfigError, "log", type(log).__name__, "a dipc.identify.Log")
    for c in LOG_COLUMNS:
        a = getattr(log, c)
        if a.shape != log.t.shape or a.ndim != 1:
            raise field_error(IdentificationError, f"{log.source}: {c}", a.shape,
                              f"one value per sample ({log.t.shape})")
        # beyond LOG_LIMIT its squares in the fit would overflow to inf
        limit = f"at most {LOG_LIMIT:g} in magnitude [{LOG_UNITS[c]}] (check the log's units)"
        for off, rule in ((~np.isfinite(a), "a finite number"), (np.abs(a) > LOG_LIMIT, limit)):
            if off.any():
                k = int(np.flatnonzero(off)[0])
                raise field_error(IdentificationError, f"{log.source} sample {k}: {c}",
                                  float(a[k]), rule)
    if len(log) < 3:
        raise field_error(IdentificationError, f"{log.source}: samples", len(log), "at least 3")
    step = np.diff(log.t)
    if np.any(step <= 0):
        k = int(np.flatnonzero(step <= 0)[0]) + 1
        raise field_error(IdentificationError, f"{log.source} sample {k}: t", float(log.t[k]),
                          f"greater than the previous sample's t = {float(log.t[k - 1])!r}")
    dt = float(np.median(step))
    off = np.abs(step - dt) > MAX_JITTER * dt
    if np.any(off):
        k = int(np.flatnonzero(off)[0]) + 1
        raise field_error(IdentificationError, f"{log.source} sample {k}: t", float(log.t[k]),
                          f"{float(log.t[k - 1]) + dt:.6g} s ± {MAX_JITTER:.0%} of the median "
                          f"step {dt:.6g} s (the filter needs uniform sampling; resample the log)")
    return dt


# ---------------------------------------------------------------------------- the fit

@dataclass(frozen=True)
class Identification:
    """The result of :func:`identify`.

    ``estimate``, ``stderr``, ``quantization_bias`` map each name of ``names`` to a value:
    ``quantization_bias`` is the bias that the encoder's quantization noise in the regressor
    gives the least-squares fit (errors in variables), estimated by SIMEX and already
    subtracted from ``estimate``; ``stderr`` the standard error of ``estimate`` (noise, and
    the SIMEX estimate's own spread). ``rel_uncertainty``: √(stderr² + (2·bias²/size)²) over
    the parameter's size (its estimate; for friction, the value that alone would explain its
    equation's rms force), the second term the linear extrapolation's error. ``residual`` is
    the weighted fit's relative residual ‖W·(τ − Y·β)‖/‖W·Y·β‖, ``residual_rms`` the rms
    residual of each equation (cart [N], joint 1 [N·m], joint 2 [N·m]), ``condition`` the
    condition number of the weighted regressor with unit columns, ``weights`` the three
    equations' weights (1/rms residual)."""

    names: tuple
    estimate: dict
    stderr: dict
    quantization_bias: dict
    prior_params: Params
    residual: float
    residual_rms: tuple
    rel_uncertainty: dict
    condition: float
    cutoff: float
    fit_cutoff: float
    rate: float
    samples: int
    source: str = "log"
    weights: tuple = field(default=(1.0, 1.0, 1.0))

    @property
    def prior(self) -> dict:
        base = base_parameters(self.prior_params)
        return {n: base.get(n, 0.0) for n in self.names}

    def params(self) -> Params:
        """A full :class:`Params` with the identified base parameters.

        Kept from the prior (measured): m1, m2, l1, l2, g. Solved for: m0 = M − m1 − m2,
        d1 = (a1 − m2·l1)/m1, d2 = a2/m2, I1 = J1 − m1·d1² − m2·l1², I2 = J2 − m2·d2²; b0 the
        fitted b0 (a negative b0 within 3 standard errors of zero is written as 0). The result
        has exactly the identified (M, a1, a2, J1, J2, b0), so it simulates the identified
        dynamics whatever the prior's masses; only the split between, say, I1 and m1·d1² rests
        on them. A split that gives a mass, a distance or an inertia ≤ 0 (< 0 for inertias) is
        refused with one line (the prior's masses or l1 do not fit the log).
        """
        p, b = self.prior_params, self.estimate
        m1, m2, l1 = p.m1, p.m2, p.l1
        m0 = b["M"] - m1 - m2
        d1 = (b["a1"] - m2 * l1) / m1
        d2 = b["a2"] / m2
        I1 = b["J1"] - m1 * d1 ** 2 - m2 * l1 ** 2
        I2 = b["J2"] - m2 * d2 ** 2
        b0 = 0.0 if -FRICTION_ZERO_SE * self.stderr["b0"] <= b["b0"] < 0.0 else b["b0"]
        checks = (("m0", m0, "M − m1 − m2", "> 0 kg"), ("d1", d1, "(a1 − m2·l1)/m1", "> 0 m"),
                  ("d2", d2, "a2/m2", "> 0 m"), ("I1", I1, "J1 − m1·d1² − m2·l1²", "≥ 0 kg·m²"),
                  ("I2", I2, "J2 − m2·d2²", "≥ 0 kg·m²"), ("b0", b0, "the fitted b0", "≥ 0 N·s/m"))
        for name, v, how, rule in checks:
            if (v < 0.0) if rule.startswith("≥") else (v <= 0.0):
                raise IdentificationError(
                    f"{name} = {how} = {v:.6g}: must be {rule}; the prior's m1 = {m1:g} kg, "
                    f"m2 = {m2:g} kg, l1 = {l1:g} m do not fit the identified base parameters "
                    f"(weigh the links, measure l1, and give them with --prior)")
        return p.replace(m0=m0, d1=d1, d2=d2, I1=I1, I2=I2, b0=b0)

    def table(self) -> str:
        """Each parameter's estimate, standard error, the quantization bias subtracted and the
        prior's value, one line each, then the residual."""
        prior = self.prior
        lines = [f"  {'':<4}{'':<22}{'estimate':>12}{'std. error':>12}{'q. bias':>11}"
                 f"{'prior':>12}  unit",
                 *(f"  {n:<4}{DESCRIPTIONS[n]:<22}{self.estimate[n]:>12.6g}"
                   f"{self.stderr[n]:>12.2g}{self.quantization_bias[n]:>+11.2g}"
                   f"{prior[n]:>12.6g}  {UNITS[n]}" for n in self.names)]
        r = self.residual_rms
        lines.append(f"  residual {self.residual:.2%} (rms: cart {r[0]:.3g} N, joint 1 "
                     f"{r[1]:.3g} N·m, joint 2 {r[2]:.3g} N·m); condition number "
                     f"{self.condition:.3g}")
        lines.append(f"  {self.samples} samples at {self.rate:g} Hz; cut-offs {self.cutoff:g} Hz "
                     f"(positions) and {self.fit_cutoff:g} Hz (fit)")
        return "\n".join(lines)

    def write(self, path, overwrite: bool = False) -> Path:
        """Write :meth:`to_toml` to ``path`` (a parameter file for ``--params``), whole or not at
        all; an existing file only with ``overwrite``."""
        return _outdir.write_text(path, self.to_toml(), overwrite=overwrite, field="out")

    def to_toml(self) -> str:
        """A parameter file (``--params FILE``): every Params field as a key, and a [source]
        table with the identification (which ``--params`` ignores)."""
        p = self.params()
        return _param_file(
            f"from {self.source}: base parameters fitted, {', '.join(KEPT)} kept from the prior.",
            {k: getattr(p, k) for k in PARAM_FIELDS},
            [f"log = {_toml_value(self.source)}",
             f"kept_from_prior = [{', '.join(_toml_value(k) for k in KEPT)}]",
             f"cutoff_hz = {_toml_float(self.cutoff)}",
             f"fit_cutoff_hz = {_toml_float(self.fit_cutoff)}",
             f"residual = {_toml_float(self.residual)}", f"samples = {self.samples}",
             "notes = " + _toml_value("fc0 and joint friction (if fitted) are not Params fields: "
                                      "the simulator does not model them")],
            estimate=self.estimate, stderr=self.stderr, quantization_bias=self.quantization_bias)


def _toml_float(v) -> str:
    return _toml_value(float(v))


def _param_file(head: str, values: dict, source: list, **tables) -> str:
    """A parameter file (``--params FILE``): the comment "Identified by dipc identify ``head``",
    every value as a key, then a [source] table of ``source`` lines and one [source.NAME]
    table of named numbers each (the identification: ``--params`` ignores them)."""
    out = [f"# Identified by dipc identify {head}", ""]
    out += [f"{k} = {_toml_float(v)}" for k, v in values.items()]
    out += ["", "[source]", *source]
    for name, vals in tables.items():
        out += ["", f"[source.{name}]", *(f"{k} = {_toml_float(v)}" for k, v in vals.items())]
    return "\n".join(out) + "\n"


def _named(names, a) -> dict:
    """The entries of ``a`` by name, as Python floats."""
    return dict(zip(names, np.asarray(a, dtype=float).tolist(), strict=True))


def _filtfilt(a: np.ndarray, cutoff: float, rate: float) -> np.ndarray:
    """``a`` along its first axis through a Butterworth low pass at ``cutoff`` [Hz] forward and
    backward (zero phase), ``rate`` [Hz] the sampling."""
    from scipy.signal import butter, sosfiltfilt

    sos = butter(FILTER_ORDER, cutoff, btype="low", fs=rate, output="sos")
    return sosfiltfilt(sos, a, axis=0)


def filtered_motion(log: Log, cutoff: float = DEFAULT_CUTOFF):
    """(q, q̇, q̈, τ) of a log, arrays (n, 3): the positions (x, θ1, θ2) filtered with zero
    phase at ``cutoff`` [Hz] and differentiated by 5-point central differences, and
    τ = (u1, u2, 0) with the inputs at mid-sample, (u[k−1] + u[k])/2 (not filtered)."""
    dt = _check_log(log)
    cutoff = _check_cutoff("cutoff", cutoff, 1.0 / dt)
    return (*_derivatives(_positions(log), dt, cutoff), _mid_inputs(log))


def _positions(log: Log) -> np.ndarray:
    return np.column_stack([log.x, np.unwrap(log.th1), np.unwrap(log.th2)])


def _derivatives(q: np.ndarray, dt: float, cutoff: float):
    """Positions filtered at ``cutoff`` [Hz] (zero phase) and their first and second derivatives by
    5-point central differences on the step ``dt`` (errors (ωh)⁴/30 and (ωh)⁴/90 of a
    sinusoid: 1e-4 at 10 Hz sampled at 200 Hz, where the 3-point second derivative of two
    ``numpy.gradient`` is off by (ωh)²/3 = 3 %); the two samples at each end by
    ``numpy.gradient`` (they are trimmed)."""
    qf = _filtfilt(q, cutoff, 1.0 / dt)
    qd = np.gradient(qf, dt, axis=0)
    qdd = np.gradient(qd, dt, axis=0)
    if len(qf) >= 5:
        a, b, c, d, e = qf[:-4], qf[1:-3], qf[2:-2], qf[3:-1], qf[4:]
        qd[2:-2] = (a - 8.0 * b + 8.0 * d - e) / (12.0 * dt)
        qdd[2:-2] = (-a + 16.0 * b - 30.0 * c + 16.0 * d - e) / (12.0 * dt * dt)
    return qf, qd, qdd


def _mid(u: np.ndarray) -> np.ndarray:
    """Inputs held from t_k to t_k+1 at mid-sample, (u[k−1] + u[k])/2 (the first as it is)."""
    mid = u.copy()
    mid[1:] = 0.5 * (u[1:] + u[:-1])
    return mid


def _mid_inputs(log: Log) -> np.ndarray:
    return np.column_stack([_mid(np.column_stack([log.u1, log.u2])), np.zeros(len(log))])


def _check_cutoff(name: str, cutoff, rate: float, hi: float | None = None) -> float:
    hi = 0.4 * rate if hi is None else hi
    if isinstance(cutoff, bool) or not isinstance(cutoff, (int, float)) \
            or not math.isfinite(cutoff) or not 0.0 < cutoff <= hi:
        raise field_error(ConfigError, name, cutoff, f"a number of Hz in (0, {hi:g}]"
                          + (f" for this log's {rate:g} Hz sampling" if name == "cutoff" else
                             " (at most the position filter's cutoff)"))
    return float(cutoff)


def identify(log: Log, prior: Params = PAPER, cutoff: float = DEFAULT_CUTOFF,
             fit_cutoff: float = DEFAULT_FIT_CUTOFF, coulomb: bool = True,
             joint_friction: bool = False, max_rel_se: float = MAX_REL_SE) -> Identification:
    """Fit the base parameters to an encoder log (module docstring: the log and the method).

    ``prior`` gives g and l1 (which the regressor needs) and each row's scale for the first
    weighting; its masses and lengths split the result (:meth:`Identification.params`).
    ``cutoff`` [Hz] is the positions' low-pass filter, ``fit_cutoff`` [Hz] the band of the fit
    (the filter applied to both sides of Y·β = τ). ``coulomb`` fits the cart's Coulomb friction
    fc0, ``joint_friction`` viscous and Coulomb friction at both joints. A log whose
    uncertainty exceeds ``max_rel_se`` of a parameter's size is refused (module docstring).
    """
    if not isinstance(prior, Params):
        raise field_error(ConfigError, "prior", type(prior).__name__, "a dipc.Params")
    if isinstance(max_rel_se, bool) or not isinstance(max_rel_se, (int, float)) \
            or not 0.0 < max_rel_se <= 1.0:
        raise field_error(ConfigError, "max_rel_se", max_rel_se, "a number in (0, 1]")
    dt = _check_log(log)
    rate = 1.0 / dt
    cutoff = _check_cutoff("cutoff", cutoff, rate)
    fit_cutoff = _check_cutoff("fit_cutoff", fit_cutoff, rate, hi=cutoff)
    names = column_names(coulomb, joint_friction)
    trim = max(5, math.ceil((4.0 / cutoff + 4.0 / fit_cutoff) * rate))
    if len(log) - 2 * trim < 10 * len(names):
        raise field_error(IdentificationError, f"{log.source}: duration",
                          float(log.t[-1] - log.t[0]),
                          f"at least {(2 * trim + 10 * len(names)) * dt:.3g} s at this rate and "
                          f"these cut-offs (4/cutoff + 4/fit_cutoff s are dropped at each end)")

    def band(a: np.ndarray) -> np.ndarray:   # the parallel filter, its edges cut
        return _filtfilt(a, fit_cutoff, rate)[trim:len(a) - trim]

    def fit_regressor(q: np.ndarray) -> np.ndarray:
        """Y of the fit, (n − 2·trim, 3, p): positions filtered and differentiated, the
        regressor, then the parallel filter (which τ gets too: Y·β = τ still holds)."""
        qf, qd, qdd = _derivatives(q, dt, cutoff)
        return band(regressor(prior.l1, prior.g, qf, qd, qdd, coulomb, joint_friction))

    q = _positions(log)
    Y = fit_regressor(q)
    tau = band(_mid_inputs(log))

    prior_beta = np.array([base_parameters(prior).get(k, 0.0) for k in names])
    size_rows = np.sqrt(np.mean(np.abs(Y * prior_beta).sum(axis=2) ** 2, axis=0))  # (3,)
    # floor: no equation claims to fit better than 0.1 % of its static scale (an idle log)
    static = np.array([prior_beta[0], prior_beta[1] + prior_beta[2], prior_beta[2]]) * prior.g
    floor = 1e-3 * static
    w = 1.0 / np.maximum(size_rows, floor)
    beta, _ = _weighted_lstsq(Y, tau, w)
    w = 1.0 / np.maximum(np.sqrt(np.mean((tau - Y @ beta) ** 2, axis=0)), floor)
    beta, (D, Hn_inv, null, lam) = _weighted_lstsq(Y, tau, w)
    se = _hac_stderr(Y, tau - Y @ beta, w, floor, D, Hn_inv,
                     lags=max(1, math.ceil(4.0 * rate / fit_cutoff)))
    beta, se, bias = _simex(fit_regressor, _filtfilt(q, cutoff, rate), q, tau, w, beta, se, null)

    res = tau - Y @ beta
    res_rms = np.sqrt(np.mean(res ** 2, axis=0))
    residual = float(np.linalg.norm(res * w) / max(np.linalg.norm((Y @ beta) * w), 1e-300))
    rel = _rel_uncertainty(names, Y, beta, se, bias, size_rows)
    condition = float(math.sqrt(lam[-1] / lam[0])) if lam[0] > 1e-12 * lam[-1] else math.inf
    poor = [k for k in range(len(names)) if not rel[k] <= max_rel_se]
    if poor:
        raise _too_poor(log, names, poor, rel, max_rel_se, _unit_hint(log, Y @ prior_beta, tau))
    return Identification(
        names=names, estimate=_named(names, beta), stderr=_named(names, se),
        quantization_bias=_named(names, bias), prior_params=prior, residual=residual,
        residual_rms=tuple(res_rms.tolist()), rel_uncertainty=_named(names, rel),
        condition=condition, cutoff=cutoff, fit_cutoff=fit_cutoff,
        rate=rate, samples=len(Y), source=log.source, weights=tuple(w.tolist()))


def _simex(fit_regressor, qf, q, tau, w, beta, se, null):
    """(estimate, standard errors, bias) corrected by SIMEX (module docstring): the smoothed
    positions ``qf`` of ``q`` requantized, ``fit_regressor(qf)`` refitted with the same weights;
    the bias grows with the noise's variance, which one more layer doubles, so the mean shift
    is subtracted (linear extrapolation to no noise)."""
    # the resolution of each position column: its smallest non-zero step (one encoder count in
    # an encoder's log; 0 for a column that never moves)
    quanta = np.array([s[s > 0].min() if np.any(s > 0) else 0.0
                       for s in np.abs(np.diff(q, axis=0)).T])
    rng = np.random.default_rng(SIMEX_SEED)
    safe = np.where(quanta > 0, quanta, 1.0)
    shifts = []
    for _ in range(SIMEX_DRAWS):
        off = rng.uniform(0.0, 1.0, 3) * quanta
        again = np.where(quanta > 0, np.round((qf + off) / safe) * quanta - off, qf)
        shifts.append(_weighted_lstsq(fit_regressor(again), tau, w)[0] - beta)
    shifts = np.array(shifts)
    bias = shifts.mean(axis=0)
    bias[null] = 0.0
    se = np.hypot(se, shifts.std(axis=0, ddof=1) / math.sqrt(SIMEX_DRAWS))
    se[null] = math.inf
    return beta - bias, se, bias


def _rel_uncertainty(names, Y, beta, se, bias, size_rows) -> np.ndarray:
    """Each parameter's uncertainty over its size (:class:`Identification`); an estimate ≤ 0
    of a mechanical parameter is not determined."""
    scale = np.where(beta > 0, beta, 0.0)
    for k, nm in enumerate(names):
        if nm not in BASE_NAMES[:5]:
            row = 0 if nm in ("b0", "fc0") else (1 if nm.endswith("1") else 2)
            col_rms = math.sqrt(float(np.mean(Y[:, row, k] ** 2)))
            scale[k] = size_rows[row] / col_rms if col_rms > 0 else 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        safe_scale = np.where(scale > 0, scale, 1.0)
        # the linear extrapolation's own error, for a bias that grows like an attenuation
        # 1/(1 + c·noise variance): about 2·bias²/size
        extrapolation = 2.0 * bias ** 2 / safe_scale
        return np.where(scale > 0, np.hypot(se, extrapolation) / safe_scale, math.inf)


def _too_poor(log: Log, names, poor, rel, max_rel_se: float, hint: str) -> IdentificationError:
    """The refusal of a log that does not determine the parameters ``poor`` (indices)."""
    parts = ", ".join(f"{names[k]} ({_pct(rel[k])})" for k in poor)
    # what moves a parameter: the link its digit names (M, b0, fc0: the cart)
    what = sorted({f"link {names[k][-1]}" if names[k][-1] in "12" else "the cart" for k in poor},
                  key=["the cart", "link 1", "link 2"].index)
    what = ", ".join(what[:-1]) + " and " + what[-1] if len(what) > 1 else what[0]
    return IdentificationError(
        f"{log.source}: too poor to identify: not excited: {parts} (uncertainty over the "
        f"parameter's size; at most {max_rel_se:.0%}): {hint}"
        f"move {what} more, or log longer ('dipc excite' simulates an input that excites "
        "all)")


def _unit_hint(log: Log, prior_tau: np.ndarray, tau: np.ndarray) -> str:
    """Why a log may fit poorly although it moves: a column in another unit than the log's.
    Angles beyond 4 turns look like degrees, a cart beyond 10 m like millimetres; logged inputs
    a thousandth (or a thousand times) of what the prior's model needs for the logged motion
    like kN (mN)."""
    hints = []
    start = max(abs(float(log.th1[0])), abs(float(log.th2[0])))
    if start > DEGREES_HINT:   # (a free link 2 may turn many times: its start, not its range)
        hints.append(f"th1 and th2 look like degrees (they start at {float(log.th1[0]):.4g}, "
                     f"{float(log.th2[0]):.4g}; a log's are in rad)")
    top = float(np.max(np.abs(log.x)))
    if top > MM_HINT:
        hints.append(f"x looks like mm (up to {top:.4g}; a log's is in m)")
    if not hints:   # the motion in its units: the inputs can be judged against the model
        for k, c in enumerate(("u1", "u2")):
            need = float(np.sqrt(np.mean(prior_tau[:, k] ** 2)))
            got = float(np.sqrt(np.mean(tau[:, k] ** 2)))
            if need > 0 and got > 0 and not 1e-2 < got / need < 1e2:
                unit = ("k" if got < need else "m") + LOG_UNITS[c]
                hints.append(f"{c} looks like {unit} (its rms is {got / need:.2g} of what the "
                             f"prior's model needs for the logged motion; a log's is in "
                             f"{LOG_UNITS[c]})")
    return "; ".join(hints) + ": convert the log, or " if hints else ""


def _hac_stderr(Y, res, w, floor, D, Hn_inv, lags: int) -> np.ndarray:
    """Standard errors of the weighted fit: the sandwich (ΦᵀΦ)⁻¹·S·(ΦᵀΦ)⁻¹ with S the
    Newey–West (Bartlett) long-run covariance of the per-sample scores Σ_i Φ_ki·r_ki over
    ``lags`` samples, plus white noise of each equation's ``floor`` (an idle log, with no
    motion and no residual, must not look exactly determined)."""
    n, _, p = Y.shape
    Phi = Y * w[None, :, None]
    scores = np.einsum("nip,ni->np", Phi, res * w[None, :])
    S = scores.T @ scores
    for lag in range(1, min(lags, n - 1) + 1):
        G = scores[lag:].T @ scores[:-lag]
        S += (1.0 - lag / (lags + 1.0)) * (G + G.T)
    for i in range(Y.shape[1]):
        S += (floor[i] * w[i]) ** 2 * (Phi[:, i, :].T @ Phi[:, i, :])
    cov = D @ Hn_inv @ D @ S @ D @ Hn_inv @ D
    return np.sqrt(np.maximum(np.diag(cov), 0.0))


def _pct(v: float) -> str:
    if not math.isfinite(v) or v >= 100.0:
        return "not determined"
    return f"{v:.0%}" if v >= 0.1 else f"{v:.1%}"


def _weighted_lstsq(Y: np.ndarray, tau: np.ndarray, w: np.ndarray):
    """β minimizing Σ_k Σ_i (w_i·(τ_ki − Y_ki·β))², by the normal equations on unit columns;
    returns β and (D, (DΦᵀΦD)⁻¹ with null directions removed, null, the eigenvalues of
    DΦᵀΦD) for the covariance (D scales Φ's columns to unit norm)."""
    p = Y.shape[2]
    Phi = (Y * w[None, :, None]).reshape(-1, p)
    rhs = (tau * w[None, :]).reshape(-1)
    norms = np.linalg.norm(Phi, axis=0)
    d = np.where(norms > 0, 1.0 / np.where(norms > 0, norms, 1.0), 1.0)
    D = np.diag(d)
    Phin = Phi * d
    H = Phin.T @ Phin
    lam, V = np.linalg.eigh(H)
    keep = lam > 1e-12 * max(lam[-1], 1e-300)
    inv_lam = np.where(keep, 1.0 / np.where(keep, lam, 1.0), 0.0)
    Hn_inv = (V * inv_lam) @ V.T
    beta = D @ (Hn_inv @ (Phin.T @ rhs))
    # the columns in a direction not kept (none when all are; a zero column's eigenvalue is 0)
    null = ((V[:, ~keep] ** 2).sum(axis=1) > 1e-8) | (norms == 0)
    return beta, (D, Hn_inv, null, lam)


# ---------------------------------------------------------------------------- any chain

#: the positions' filter of a chain's fit [Hz] (DFKI's 500 Hz logs: above the motion's 3–5 Hz)
CHAIN_CUTOFF = 20.0
#: the fit bands cross-validation chooses from [Hz]
FIT_BANDS = (1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 10.0)
#: the band a held-out prediction is judged in [Hz] (the same for every candidate fit band)
EVAL_BAND = 3.0
#: a coordinate that moves less than this over a log [rad or m] is held (by a brake or a motor's
#: own position loop): its equation carries a force the log does not record, and is left out
STILL = 0.01


@dataclass(frozen=True)
class _Motion:
    """One log made ready for the fit: the regressor before the fit band, the inputs on the
    coordinates (B·u), which equations (rows) hold, on a uniform grid of step ``dt``."""

    source: str
    dt: float
    Y: np.ndarray
    tau: np.ndarray
    rows: np.ndarray
    trim: int

    def band(self, f: float):
        """(Y, τ) in the band ``f`` [Hz] (the parallel filter on both), edges cut, the held
        coordinates' equations zeroed."""
        cut = self.trim + math.ceil(4.0 / f / self.dt)
        Y = _filtfilt(self.Y, f, 1.0 / self.dt)[cut:len(self.Y) - cut] * self.rows[None, :, None]
        tau = _filtfilt(self.tau, f, 1.0 / self.dt)[cut:len(self.tau) - cut] * self.rows[None, :]
        return Y, tau


def _chain_motion(log, plant, kept: dict, bp, cutoff: float) -> _Motion:
    """A :class:`dipc.logs.RunLog` on a uniform grid at its median step (positions linearly
    interpolated, inputs held as logged, then taken at mid-sample), its positions filtered at
    ``cutoff`` and differentiated, and the base-parameter regressor."""
    t = np.asarray(log.t, dtype=np.float64)
    dt = float(np.median(np.diff(t)))
    if len(t) < 200:
        raise field_error(IdentificationError, f"{log.source}: samples", len(t), "at least 200")
    cutoff = _check_cutoff("cutoff", cutoff, 1.0 / dt)
    grid = t[0] + dt * np.arange(int((t[-1] - t[0]) / dt) + 1)
    pos = np.asarray(log.states)[:, 0::2]
    angle = np.asarray(plant.state.angles, dtype=bool)[0::2]
    pos = np.where(angle, np.unwrap(pos, axis=0), pos)
    q = np.column_stack([np.interp(grid, t, pos[:, j]) for j in range(pos.shape[1])])
    held = np.asarray(log.inputs)[np.clip(np.searchsorted(t, grid, side="right") - 1, 0,
                                          len(t) - 2)]
    tau = _mid(held) @ plant.actuation.T
    qf, qd, qdd = _derivatives(q, dt, cutoff)
    Y = chain_regressor(bp, kept, qf, qd, qdd)
    rows = (np.ptp(q, axis=0) >= STILL).astype(float)
    return _Motion(log.source, dt, Y, tau, rows, max(5, math.ceil(4.0 / cutoff / dt)))


def _fit_parts(parts, size_rows):
    """Least squares on the stacked parts, each equation weighted by 1/(its rms residual)
    (two passes; the first by ``size_rows``); returns β, the weights, the stacked (Y, τ) and
    the solver's (D, H⁻¹, null, λ)."""
    Y = np.concatenate([p[0] for p in parts])
    tau = np.concatenate([p[1] for p in parts])
    floor = 1e-3 * size_rows
    w = 1.0 / np.maximum(size_rows, floor)
    for _ in range(2):
        beta, aux = _weighted_lstsq(Y, tau, w)
        n_rows = np.maximum((np.abs(Y).sum(axis=2) > 0).sum(axis=0), 1)
        rms = np.sqrt(((tau - Y @ beta) ** 2).sum(axis=0) / n_rows)
        w = 1.0 / np.maximum(rms, floor)
    beta, aux = _weighted_lstsq(Y, tau, w)
    return beta, w, Y, tau, aux


def _prediction(Y, tau, beta):
    """Per coordinate: the share of the torque's variance explained and the rms error (NaN for
    an equation left out or with no torque)."""
    r = tau - Y @ beta
    var = tau.var(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        vaf = np.where(var > 0, 1.0 - r.var(axis=0) / np.where(var > 0, var, 1.0), np.nan)
    rms = np.sqrt(np.mean(r ** 2, axis=0))
    used = np.abs(Y).sum(axis=(0, 2)) > 0
    return np.where(used, vaf, np.nan), np.where(used, rms, np.nan)


def _folds(motions):
    """Cross-validation folds: each log held out in turn; one log: its two halves."""
    if len(motions) > 1:
        return [([m for m in motions if m is not h], [h]) for h in motions]
    m = motions[0]
    half = len(m.Y) // 2
    a, b = (_Motion(m.source + f" ({k} half)", m.dt, Y, tau, m.rows, m.trim)
            for k, Y, tau in (("first", m.Y[:half], m.tau[:half]),
                              ("second", m.Y[half:], m.tau[half:])))
    return [([a], [b]), ([b], [a])]


@dataclass(frozen=True)
class ChainIdentification:
    """The result of :func:`identify_chain`: ``names`` the base parameters
    (:mod:`dipc.plants.regressor`), ``estimate`` and ``stderr`` by name, ``prior_base`` the
    prior's values; ``fit_band`` [Hz] the band chosen, ``cv`` {band: mean unexplained share of
    the held-out torque's variance in ``eval_band``}; ``heldout`` one row per fold (source, and
    per coordinate the variance explained and the rms error of the fit without it and of the
    prior, in ``eval_band``); ``params`` the physical set (:meth:`physical`)."""

    plant: str
    names: tuple
    estimate: dict
    stderr: dict
    prior_base: dict
    prior: dict
    fit_band: float
    eval_band: float
    cutoff: float
    cv: dict
    heldout: tuple
    sources: tuple
    samples: int
    torque_peak: tuple
    units: dict

    def physical(self) -> dict:
        """A full parameter set with exactly the identified base parameters: the lengths, g,
        gear ratios, kf and the link masses kept from the prior; from the tip, d_i = (a_i −
        m_{>i}·l_i)/m_i, I_i = J_i − m_i·d_i² − m_{>i}·l_i² (− gr1²·Ir1 on link 1), m0 = M − Σm;
        rotor 1's inertia equal to rotor 2's when the prior's are equal (one motor type, as
        DFKI's single Ir), else the prior's (and a rotor without gear, part of the J before
        it, the prior's); the friction as fitted."""
        ch = shipped(self.plant)
        p, b = dict(self.prior), self.estimate
        n = ch.n_links
        for k in b:
            if k[:2] in ("Ir", "b0") or (k[0] in "bc" and k[1:].isdigit()) or k.startswith("cf"):
                p[k] = b[k]
        if "Ir2" in b and self.prior["Ir1"] == self.prior["Ir2"]:
            p["Ir1"] = b["Ir2"]
        for i in range(n, 0, -1):
            beyond = sum(p[f"m{k}"] for k in range(i + 1, n + 1))
            m, li = p[f"m{i}"], p[f"l{i}"]
            p[f"d{i}"] = (b[f"a{i}"] - beyond * li) / m
            rotor = p["gr1"] ** 2 * p["Ir1"] if (ch.drives and i == 1) else 0.0
            if ch.drives and i < n and f"Ir{i + 1}" not in b:    # a rotor without gear
                rotor += p[f"Ir{i + 1}"]
            p[f"I{i}"] = b[f"J{i}"] - m * p[f"d{i}"] ** 2 - beyond * li ** 2 - rotor
        if ch.has_cart:
            p["m0"] = b["M"] - sum(p[f"m{k}"] for k in range(1, n + 1))
        return p

    def table(self) -> str:
        """Each base parameter's estimate, standard error and prior; the band chosen; the
        held-out prediction."""
        lines = [f"  {'':<6}{'estimate':>12}{'std. error':>12}{'prior':>12}  unit",
                 *(f"  {n:<6}{self.estimate[n]:>12.6g}{self.stderr[n]:>12.2g}"
                   f"{self.prior_base[n]:>12.6g}  {self.units[n]}" for n in self.names)]
        cv = ", ".join(f"{f:g} Hz {s:.3f}" for f, s in self.cv.items())
        how = "by cross-validation" if len(self.cv) > 1 else "as given"
        lines.append(f"  fit band {self.fit_band:g} Hz {how} (unexplained share of the "
                     f"held-out torque variance in {self.eval_band:g} Hz: {cv})")
        coords = shipped(self.plant).coordinates
        for h in self.heldout:
            parts = [f"{c}: {v:.1%} (prior {pv:.1%}), rms {r:.3g} (prior {pr:.3g})"
                     for c, v, r, pv, pr in zip(coords, h["vaf"], h["rms"], h["prior_vaf"],
                                                h["prior_rms"], strict=True)
                     if math.isfinite(v)]
            lines.append(f"  held out {h['source']}: " + ("; ".join(parts) or "no driven joint"))
        return "\n".join(lines)

    def to_toml(self) -> str:
        """A parameter file for ``--params`` (every field of the plant), with a [source] table
        of the identification (which ``--params`` ignores)."""
        p = self.physical()
        return _param_file(
            f"--plant {self.plant} from {', '.join(self.sources)}: base parameters fitted in a "
            f"{self.fit_band:g} Hz band; lengths, g, gear ratios, kf and link masses kept from "
            "the prior.", {k: p[k] for k in shipped(self.plant).param_fields},
            ["logs = [" + ", ".join(_toml_value(s) for s in self.sources) + "]",
             f"fit_band_hz = {_toml_float(self.fit_band)}",
             f"cutoff_hz = {_toml_float(self.cutoff)}", f"samples = {self.samples}"],
            estimate=self.estimate, stderr=self.stderr)

    def to_yml(self) -> str:
        """DFKI's ``model_parameters.yml`` of the physical set (the two-link arm only;
        :func:`dipc.dfki_files.params_to_model`): torque limits the logs' peak torque of each
        driven joint (rounded up to 0.1 N·m), 0 for a passive one."""
        if shipped(self.plant).params_file != "double_pendulum":
            raise field_error(ConfigError, "out", "*.yml", "a .toml name for the "
                              f"{self.plant} (DFKI's model_parameters.yml is the two-link arm's)")
        raw = params_to_model(self.physical(), self.torque_peak)
        head = (f"# Identified by dipc identify --plant {self.plant} from "
                f"{', '.join(self.sources)} ({self.fit_band:g} Hz band); DFKI's conventions\n")
        return head + "".join(f"{k}: {float(v)!r}\n" for k, v in raw.items())

    def write(self, path, overwrite: bool = False) -> Path:
        """:meth:`to_yml` for a ``.yml``/``.yaml`` name, else :meth:`to_toml`; whole or not at
        all, an existing file only with ``overwrite``."""
        text = self.to_yml() if is_model_file(path) else self.to_toml()
        return _outdir.write_text(path, text, overwrite=overwrite, field="out")


def torque_prediction(log, plant, params, cutoff: float = CHAIN_CUTOFF,
                      band: float = EVAL_BAND):
    """How well a parameter set (a PlantParams of ``plant``, or a dict of its fields) predicts
    a log's torques from its motion: per coordinate, the share of the torque's variance
    explained and the rms error, positions filtered at ``cutoff`` and differentiated, both
    sides in ``band`` [Hz] (NaN for a held coordinate or one without torque)."""
    p = params if isinstance(params, dict) else params.as_dict()
    bp = chain_base(shipped(plant.name), p)
    m = _chain_motion(log, plant, p, bp, cutoff)
    with np.errstate(divide="ignore", invalid="ignore"):
        return _prediction(*m.band(band), bp.values(p))


def identify_chain(logs, plant, prior, cutoff: float = CHAIN_CUTOFF, fit_cutoff=None,
                   bands=FIT_BANDS, eval_band: float = EVAL_BAND) -> ChainIdentification:
    """Fit a chain's base parameters (:mod:`dipc.plants.regressor`) to logs
    (:class:`dipc.logs.RunLog`) of ``plant`` (a :class:`dipc.core.plant.Plant` generated from
    a chain); ``prior`` (its PlantParams) gives the lengths, g, gear ratios, kf, the masses for
    the physical split and each equation's first weight.

    Positions are filtered with zero phase at ``cutoff`` and differentiated; both sides of
    Y·β = B·u then go through the fit band's filter. The band is ``fit_cutoff`` if given, else
    the one of ``bands`` whose fits best predict the logs they did not see (each log held out
    in turn; one log: its halves), judged in ``eval_band`` for every candidate alike. The
    final fit uses every log; standard errors as :func:`identify`'s (Newey–West sandwich)."""
    ch = shipped(plant.name)
    kept = prior.as_dict()
    bp = chain_base(ch, kept)
    motions = [_chain_motion(log, plant, kept, bp, cutoff) for log in logs]
    rate = 1.0 / min(m.dt for m in motions)
    eval_band = _check_cutoff("eval_band", eval_band, rate, hi=cutoff)
    prior_beta = bp.values(kept)
    allm = [m.band(eval_band) for m in motions]
    size_rows = np.sqrt(np.mean(np.concatenate(
        [np.abs(Y * prior_beta).sum(axis=2) ** 2 for Y, _ in allm]), axis=0))
    size_rows = np.where(size_rows > 0, size_rows, 1.0)
    null = _fit_parts(allm, size_rows)[4][2]
    if null.any():
        raise IdentificationError(
            f"{', '.join(m.source for m in motions)}: not determined by these logs: "
            f"{', '.join(n for n, u in zip(bp.names, null, strict=True) if u)} (a joint held "
            f"still or moved too little): move every joint, or add logs that do")
    cands = ([f for f in bands if f <= cutoff] if fit_cutoff is None
             else [_check_cutoff("fit_cutoff", fit_cutoff, rate, hi=cutoff)])
    folds = _folds(motions)
    cv, fold_fits = _cross_validate(folds, cands, size_rows, eval_band, 10 * len(bp.names))
    best = min(cv, key=cv.get)
    if not math.isfinite(cv[best]):
        raise IdentificationError(
            f"{', '.join(m.source for m in motions)}: too short to fit and cross-validate in "
            f"a band of {', '.join(f'{f:g}' for f in cands)} Hz (4/band s are dropped at each "
            f"end of each log, or of each half of a single log): give longer logs or more")
    cv = {f: v for f, v in cv.items() if math.isfinite(v)}
    # each held-out log's prediction by the fit without it, beside the prior's
    prior_fits = [_prediction(*test[0].band(eval_band), prior_beta) for _, test in folds]
    heldout = [{"source": test[0].source, "vaf": vaf.tolist(), "rms": rms.tolist(),
                "prior_vaf": pv.tolist(), "prior_rms": pr.tolist()}
               for (_, test), (_b, vaf, rms), (pv, pr) in zip(folds, fold_fits[best], prior_fits,
                                                              strict=True)]
    beta, w, Y, tau, (D, Hn_inv, null, _lam) = _fit_parts([m.band(best) for m in motions],
                                                          size_rows)
    se = _hac_stderr(Y, tau - Y @ beta, w, 1e-3 * size_rows, D, Hn_inv,
                     lags=max(1, math.ceil(4.0 * rate / best)))
    se[null] = math.inf
    peak = np.max(np.concatenate([np.abs(np.asarray(lg.inputs[:-1]) @ plant.actuation.T)
                                  for lg in logs]), axis=0)
    return ChainIdentification(
        plant=plant.name, names=bp.names, estimate=_named(bp.names, beta),
        stderr=_named(bp.names, se), prior_base=_named(bp.names, prior_beta), prior=kept,
        fit_band=best, eval_band=eval_band,
        cutoff=float(cutoff), cv=cv, heldout=tuple(heldout),
        sources=tuple(m.source for m in motions), samples=int(len(Y)),
        torque_peak=tuple(math.ceil(10.0 * v) / 10.0 for v in peak), units=bp.units)


def _cross_validate(folds, cands, size_rows, eval_band: float, need: int):
    """({band: mean unexplained share of the held-out logs' torque variance (inf: a band
    whose filter edges leave too little of a log)}, {band: each fold's (beta, vaf, rms)})."""
    cv, fold_fits = {}, {}
    for f in cands:
        scores, fits = [], []
        for train, test in folds:
            parts, held = [m.band(f) for m in train], test[0].band(eval_band)
            if sum(len(Y) for Y, _ in parts) < need or len(held[0]) < need:
                scores = []   # the band's filter edges leave too little of a log
                break
            beta, w, *_ = _fit_parts(parts, size_rows)
            vaf, rms = _prediction(*held, beta)
            scores += [1.0 - v for v in vaf if math.isfinite(v)]
            fits.append((beta, vaf, rms))
        cv[f] = float(np.mean(scores)) if scores else math.inf
        fold_fits[f] = fits
    return cv, fold_fits


# ---------------------------------------------------------------------------- excitation

def multisine(duration: float, rate: float, band, rng: np.random.Generator) -> np.ndarray:
    """A multisine with unit peak sampled at ``rate`` over ``duration``: every frequency
    k/duration in ``band`` [Hz] with equal amplitude and a random phase from ``rng``, faded in
    over the first second (a raised cosine)."""
    n = int(round(duration * rate)) + 1
    t = np.arange(n) / rate
    lo, hi = band
    ks = np.arange(max(1, math.ceil(lo * duration - 1e-9)), math.floor(hi * duration + 1e-9) + 1)
    if ks.size == 0:
        ks = np.array([max(1, round(0.5 * (lo + hi) * duration))])
    phase = rng.uniform(0.0, 2.0 * math.pi, ks.size)
    s = np.sin(2.0 * math.pi * np.outer(t, ks / duration) + phase).sum(axis=1)
    s *= np.where(t < 1.0, 0.5 - 0.5 * np.cos(math.pi * np.minimum(t, 1.0)), 1.0)   # the fade-in
    return s / max(np.max(np.abs(s)), 1e-300)


class ExcitationInput:
    """The input of :func:`excite`: u1 = u1_peak·s1(t) − kp·x − kd·ẋ (a PD on the cart's
    position, so that it stays on its rail; the logged u1 is this total), u2 = u2_peak·s2(t),
    s1, s2 two independent :func:`multisine` signals. A controller for :func:`dipc.simulate`."""

    mode_names = ("excite",)
    mode_code = 0

    def __init__(self, s1: np.ndarray, s2: np.ndarray, rate: float, u1_peak: float,
                 u2_peak: float, kp: float, kd: float):
        self.s1, self.s2, self.rate = s1 * u1_peak, s2 * u2_peak, rate
        self.kp, self.kd = kp, kd

    def reset(self) -> None:
        pass

    def __call__(self, t, s):
        k = min(int(round(t * self.rate)), len(self.s1) - 1)
        return (float(self.s1[k] - self.kp * s[0] - self.kd * s[1]), float(self.s2[k]))


def _positive(name: str, v, unit: str, allow_zero: bool = False, most: float = math.inf) -> float:
    """``v`` as a float: finite, > 0 (≥ 0 with ``allow_zero``) and at most ``most`` (a peak
    beyond :data:`LOG_LIMIT` makes a log no fit can read)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
            or (v < 0 if allow_zero else v <= 0) or v > most:
        top = f" and ≤ {most:g}" if math.isfinite(most) else ""
        raise field_error(ConfigError, name, v,
                          f"a finite number {'≥' if allow_zero else '>'} 0{top} {unit}")
    return float(v)


def excite(params: Params = PAPER, duration: float = 30.0, seed=0, rate: float = 1000.0,
           band=EXCITE_BAND, u1_peak: float = 6.0, u2_peak: float = 0.8,
           cart_frequency: float = 0.5, counts_per_rev: int = COUNTS_PER_REV,
           cart_resolution: float = CART_RESOLUTION, initial_state=HANGING) -> Log:
    """An exciting input (:class:`ExcitationInput`: multisines in ``band`` [Hz] with peaks
    ``u1_peak`` [N] and ``u2_peak`` [N·m], a cart PD of natural frequency ``cart_frequency``
    [Hz] with damping 0.7 on the plant's total mass) simulated on ``params`` from
    ``initial_state`` (hanging at rest) at ``rate`` [Hz] (the project's RK4 in steps of at
    most 1 ms, inputs held over each sample), and its encoder log: angles rounded to
    ``counts_per_rev`` counts per revolution, the cart to ``cart_resolution`` [m]. ``seed``: an
    int or a ``numpy.random.Generator`` (the phases).
    """
    if not isinstance(params, Params):
        raise field_error(ConfigError, "params", type(params).__name__, "a dipc.Params")
    duration = _positive("duration", duration, "s")
    rate = _positive("rate", rate, "Hz")
    if not 100 <= duration * rate <= MAX_EXCITE_SAMPLES:
        raise field_error(ConfigError, "duration", duration,
                          f"in [{100 / rate:g}, {MAX_EXCITE_SAMPLES / rate:g}] s (100 to "
                          f"{MAX_EXCITE_SAMPLES:g} samples at {rate:g} Hz)")
    try:
        lo, hi = (float(b) for b in band)
    except (TypeError, ValueError):
        raise field_error(ConfigError, "band", band, "two frequencies lo < hi [Hz]") from None
    if not (0 < lo < hi < 0.5 * rate and math.isfinite(hi)):
        raise field_error(ConfigError, "band", band,
                          f"two frequencies 0 < lo < hi < {0.5 * rate:g} Hz")
    u1_peak = _positive("u1_peak", u1_peak, "N", allow_zero=True, most=LOG_LIMIT)
    u2_peak = _positive("u2_peak", u2_peak, "N·m", allow_zero=True, most=LOG_LIMIT)
    cart_frequency = _positive("cart_frequency", cart_frequency, "Hz")
    if isinstance(counts_per_rev, bool) or not isinstance(counts_per_rev, (int, np.integer)) \
            or counts_per_rev < 1:
        raise field_error(ConfigError, "counts_per_rev", counts_per_rev, "an integer ≥ 1")
    cart_resolution = _positive("cart_resolution", cart_resolution, "m")
    if not isinstance(seed, np.random.Generator) and (
            isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
        raise field_error(ConfigError, "seed", seed, "an integer ≥ 0 or a numpy.random.Generator")
    rng = np.random.default_rng(seed)   # a Generator as it is
    s1, s2 = (multisine(duration, rate, (lo, hi), rng) for _ in range(2))   # u1's phases first
    mass = params.m0 + params.m1 + params.m2
    wc = 2.0 * math.pi * cart_frequency
    ctrl = ExcitationInput(s1, s2, rate, u1_peak, u2_peak, mass * wc ** 2, 2.0 * 0.7 * mass * wc)
    states, inputs = _simulate(params, ctrl, initial_state, n_samples=len(s1), rate=rate)
    quantum = 2.0 * math.pi / int(counts_per_rev)
    step = np.array([cart_resolution, quantum, quantum])   # one count of each encoder
    x, th1, th2 = (np.round(states / step) * step).T
    return Log(t=np.arange(len(s1)) / rate, x=x, th1=th1, th2=th2, u1=inputs[:, 0],
               u2=inputs[:, 1], source="excite")


def _simulate(params: Params, ctrl: ExcitationInput, initial_state, n_samples: int, rate: float):
    """The plant under ``ctrl`` sampled at ``rate`` with the inputs held: the project's RK4
    (:func:`dipc._sim_core.integrate_hold`, steps of at most :data:`dipc.sim.MAX_STEP`), as
    :func:`dipc.simulate`'s Python engine does, without its per-sample bookkeeping (40 times
    faster here). Returns the positions (x, θ1, θ2) and the inputs, one row per sample."""
    from .._sim_core import integrate_hold
    from ..model import check_state
    from ..sim import MAX_STEP

    s = tuple(float(v) for v in check_state(initial_state, "initial_state"))
    p = params.as_array()
    sub = max(1, math.ceil(1.0 / (MAX_STEP * rate) - 1e-9))
    h = 1.0 / (rate * sub)
    pos = np.empty((n_samples, 3))
    u = np.empty((n_samples, 2))
    for k in range(n_samples):
        u1, u2 = u[k] = ctrl(k / rate, s)
        pos[k] = s[0], s[2], s[4]
        s = integrate_hold(p, *s, u1, u2, h, sub)
        if not all(math.isfinite(v) for v in s):
            raise DipcError(f"the excitation run went non-finite at t = {(k + 1) / rate:.3g} s: "
                            f"lower u1_peak / u2_peak")
    return pos, u


__all__ = ["BASE_NAMES", "LOG_COLUMNS", "ChainIdentification", "ExcitationInput",
           "Identification", "IdentificationError", "Log", "base_parameters", "column_names",
           "excite", "filtered_motion", "identify", "identify_chain", "multisine", "read_log",
           "regressor", "torque_prediction"]
