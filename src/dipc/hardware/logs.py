"""Recorded runs of a plant, read as one record: dipc's own log format and DFKI's.

**dipc's log** (docs/real-data.md): a CSV file (optionally gzip-compressed, ``.csv.gz``) with
one header line and one row per sample, SI units, in the plant's own names and coordinates:

* ``t`` [s], strictly increasing; the steps may jitter and some may be late: they are **used as
  they are** (nothing is resampled: a replay integrates each logged interval with its own
  length);
* every state entry of the plant (``th1, th1d, th2, th2d`` for the two-link arm; ``x, xd, th1,
  …`` for the DIPC), rates optional: a log without them gets them by central differences of
  the positions (``numpy.gradient`` on the logged times);
* every input of the plant (``u1``, …), each the input **applied from this row's t until the
  next row's** (zero-order hold; the last row's input is never applied and may be empty or NaN);
* other columns are ignored (the ``mode`` of a run's record).

The DIPC's encoder log that ``dipc identify`` fits (``t,x,th1,th2,u1,u2``, :mod:`dipc.identify`)
is such a log of the ``dipc`` plant without the rates, read with ``held_last`` (the fit uses
the last row's inputs too).

What ``dipc simulate --out DIR`` writes, ``trajectory.csv`` and ``trajectory.npz``, is such a
log. **DFKI's** ``trajectory.csv`` (columns ``time, pos_meas1, pos_meas2, vel_meas1, vel_meas2,
…, tau_con1, tau_con2, …, tau_meas1, tau_meas2``, gzip allowed) reads as the double_pendulum's
log: θ1 = pos_meas1 − π/2, θ2 = pos_meas2, the measured rates, and as inputs the commanded
torques ``tau_con`` (or, with ``torque="measured"``, the motor's ``tau_meas``).
"""

from __future__ import annotations

import csv
import gzip
import io
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._util import outdir as _outdir
from .._util.values import _toml_value
from ..errors import ConfigError, field_error
from ..plants.chain import SHIPPED
from ..sim.trajectory import Trajectory

#: the columns a DFKI trajectory.csv must have
DFKI_COLUMNS = ("time", "pos_meas1", "pos_meas2", "vel_meas1", "vel_meas2", "tau_con1",
                "tau_con2", "tau_meas1", "tau_meas2")
TORQUES = {"commanded": "tau_con", "measured": "tau_meas"}


@dataclass(frozen=True)
class RunLog:
    """A recorded run: ``t`` (n,) [s], ``states`` (n, plant states) in the plant's order and
    coordinates, ``inputs`` (n, plant inputs), each held from ``t[i]`` to ``t[i+1]``;
    ``plant`` the plant's name, ``source`` where it was read, ``extra`` other logged columns
    by name (DFKI's: the other torque)."""

    t: np.ndarray
    states: np.ndarray
    inputs: np.ndarray
    plant: str
    source: str = "log"
    extra: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.t)

    @property
    def steps(self) -> np.ndarray:
        """The logged sample intervals [s], as they are."""
        return np.diff(self.t)


def write_csv(path, header, data, overwrite: bool = False, field: str = "path") -> Path:
    """The columns of ``data`` (n, len(header)) as CSV under one header line, 17 significant
    digits (they read back exactly), whole or not at all; an existing file only with
    ``overwrite``."""
    with _outdir.atomic_write(path, overwrite, field=field) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="") as fh:
            fh.write(",".join(header) + "\n")
            np.savetxt(fh, data, fmt="%.17g", delimiter=",")
    return Path(path)


def _open_text(path: Path):
    try:
        if path.suffix == ".gz":
            return io.TextIOWrapper(gzip.open(path, "rb"), encoding="utf-8-sig", newline="")
        return open(path, encoding="utf-8-sig", newline="")
    except IsADirectoryError:
        raise ConfigError(f"LOG = {str(path)!r}: must be a CSV file, not a folder") from None
    except OSError as exc:
        raise ConfigError(f"LOG = {str(path)!r}: must be a readable CSV file ({exc})") from None


@dataclass(frozen=True)
class _Rows:
    """A log's rows as read: ``values`` (n, columns) floats (NaN for an empty or non-numeric
    cell), each row's ``lines`` in the file, and the ``raw`` text of the rows with a cell that
    is not a finite number (by row index), for the error line."""

    path: Path
    header: list
    values: np.ndarray
    lines: np.ndarray
    raw: dict = field(default_factory=dict)

    def col(self, name: str) -> np.ndarray:
        return self.values[:, self.header.index(name)]

    def shown(self, i: int, name: str, value: float):
        """A cell for an error line: its text as written, else ``value``."""
        row = self.raw.get(i)
        return row[self.header.index(name)].strip() if row and name in self.header else value


def _read_csv(path: Path, header_hint: str = "") -> _Rows:
    """The CSV's rows (:class:`_Rows`); ``header_hint`` the columns the empty file's error
    names."""
    with _open_text(path) as fh:
        try:
            reader = csv.reader(fh)
            header = [h.strip() for h in next(reader, [])]
            rows, lines, raw = [], [], {}
            for line, row in enumerate(reader, start=2):
                if not row or all(not v.strip() for v in row):
                    continue
                if len(row) != len(header):
                    raise ConfigError(f"{path} line {line}: {len(row)} values: must have "
                                      f"{len(header)}, one per column of the header")
                values = [_number(v) for v in row]
                if not all(math.isfinite(v) for v in values):
                    raw[len(rows)] = row
                rows.append(values)
                lines.append(line)
        except (UnicodeDecodeError, csv.Error, EOFError, OSError, gzip.BadGzipFile) as exc:
            raise ConfigError(f"{path}: not a (gzip) text CSV file ({exc})") from None
    if not header:
        raise ConfigError(f"{path}: empty: must start with a header line"
                          + (f" naming {header_hint}" if header_hint else ""))
    if not rows:
        raise ConfigError(f"{path}: no data: must have rows after the header line")
    return _Rows(path, header, np.array(rows, dtype=np.float64), np.array(lines), raw)


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        return math.nan


def _checked(rows: _Rows, names, t, states, inputs, units=None, held_last=False) -> None:
    """t increasing; every state finite; every input finite but the last row's (with
    ``held_last`` that one too); ``names`` (state columns, input columns) and ``units`` (their
    units, or None) for the error line."""
    where = f"{rows.path} line "
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        k = bad[0]
        raise field_error(ConfigError, f"{where}{rows.lines[k]}: t",
                          rows.shown(k, "t", t[k]), "a finite number [s]")
    step = np.diff(t)
    if np.any(step <= 0):
        k = int(np.flatnonzero(step <= 0)[0]) + 1
        raise field_error(ConfigError, f"{where}{rows.lines[k]}: t", float(t[k]),
                          f"greater than the previous line's t = {float(t[k - 1])!r}")
    units = units or ((), ())
    for block, cols, unit in ((states, names[0], units[0]),
                              (inputs if held_last else inputs[:-1], names[1], units[1])):
        bad = np.argwhere(~np.isfinite(block))
        if bad.size:
            i, j = bad[0]
            raise field_error(ConfigError, f"{where}{rows.lines[i]}: {cols[j]}",
                              rows.shown(i, cols[j], float(block[i, j])),
                              "a finite number" + (f" [{unit[j]}]" if unit else ""))
    if len(t) < 2:
        raise field_error(ConfigError, f"{rows.path}: samples", len(t), "at least 2")


def read_dfki(path, torque: str = "commanded") -> RunLog:
    """DFKI's ``trajectory.csv`` (gzip allowed) as the double_pendulum's log (module
    docstring); ``torque`` "commanded" (``tau_con``) or "measured" (``tau_meas``)."""
    return _dfki_log(_read_csv(Path(path), ",".join(DFKI_COLUMNS)), torque)


def _dfki_log(rows: _Rows, torque: str) -> RunLog:
    if torque not in TORQUES:
        raise field_error(ConfigError, "torque", torque, "one of " + ", ".join(TORQUES))
    missing = [c for c in DFKI_COLUMNS if c not in rows.header]
    if missing:
        raise ConfigError(f"{rows.path}: column {missing[0]!r} missing: a DFKI trajectory.csv "
                          f"has {', '.join(DFKI_COLUMNS)}")
    col = {c: rows.col(c) for c in DFKI_COLUMNS}
    states = np.column_stack([col["pos_meas1"] - 0.5 * math.pi, col["vel_meas1"],
                              col["pos_meas2"], col["vel_meas2"]])
    key, other = TORQUES[torque], TORQUES["measured" if torque == "commanded" else "commanded"]
    inputs = np.column_stack([col[f"{key}1"], col[f"{key}2"]])
    _checked(rows, (("pos_meas1", "vel_meas1", "pos_meas2", "vel_meas2"),
                    (f"{key}1", f"{key}2")), col["time"], states, inputs)
    extra = {f"{other}{i}": col[f"{other}{i}"] for i in (1, 2)}
    return RunLog(col["time"].copy(), states, inputs, "double_pendulum", str(rows.path), extra)


def read_log(path, plant, torque: str = "commanded", *, held_last: bool = False) -> RunLog:
    """A log of ``plant`` (a :class:`dipc.core.plant.Plant`): dipc's CSV format (module
    docstring), a run's ``trajectory.npz``, or DFKI's ``trajectory.csv`` (recognized by its
    ``pos_meas1`` column; for the two-link arm and its variants, ``torque`` as in
    :func:`read_dfki`). With ``held_last`` the last row's input must be a finite number too
    (a fit that uses it: :mod:`dipc.identify`'s encoder log, module docstring)."""
    path = Path(path)
    names, inputs = plant.state.names, plant.inputs.names
    if path.suffix == ".npz":
        return _from_trajectory(path, plant, held_last)
    need = ["t"] + [n for n in names if not n.endswith("d")] + list(inputs)
    rows = _read_csv(path, ",".join(need))
    if "pos_meas1" in rows.header:
        return _to_variant(_dfki_log(rows, torque), plant)
    missing = [c for c in need if c not in rows.header]
    if missing:
        raise ConfigError(
            f"{path}: column {missing[0]!r} missing: a log of {plant.name} has "
            f"{','.join(need)} (and optionally the rates "
            f"{','.join(n for n in names if n not in need)}; line 1 has "
            f"{','.join(rows.header) or 'nothing'})")
    t = rows.col("t")
    logged = [j for j, n in enumerate(names) if n in rows.header]
    states = np.empty((len(t), len(names)))
    states[:, logged] = np.column_stack([rows.col(names[j]) for j in logged])
    u = np.column_stack([rows.col(c) for c in inputs])
    units = ([plant.state.units[j] for j in logged], plant.inputs.units)
    _checked(rows, ([names[j] for j in logged], inputs), t, states[:, logged], u, units,
             held_last)
    for j in set(range(len(names))) - set(logged):   # a rate not logged: central differences
        states[:, j] = np.gradient(states[:, j - 1], t)
    return RunLog(t, states, u, plant.name, str(path))


def _to_variant(log: RunLog, plant) -> RunLog:
    """A double_pendulum log as one of its actuation variants' (its driven joints' torques)."""
    ch = SHIPPED.get(plant.name)
    if ch is None or ch.params_file != "double_pendulum":
        raise field_error(ConfigError, "plant", plant.name, "the two-link arm for a DFKI log: "
                          "double_pendulum, pendubot or acrobot")
    cols = [i for i, a in enumerate(ch.actuated) if a]
    return RunLog(log.t, log.states, log.inputs[:, cols], plant.name, log.source, log.extra)


def _from_trajectory(path: Path, plant, held_last: bool) -> RunLog:
    tr = Trajectory.load(path)
    if tr.plant != plant.name:
        raise field_error(ConfigError, "plant", plant.name, f"the record's ({tr.plant!r})")
    rows = _Rows(path, [], np.empty((0, 0)), np.arange(len(tr.t)))
    _checked(rows, (tr.state_names, tr.input_names), tr.t, tr.states, tr.inputs,
             held_last=held_last)
    return RunLog(tr.t, tr.states, tr.inputs, plant.name, str(path))


# ---- a rig profile from a log ------------------------------------------------------------------

#: the lags [samples] the command-to-torque fit tries
PROFILE_LAGS = range(11)
#: a logged velocity is "the backward difference" when it matches (q_k − q_{k−1})/(t_k − t_{k−1})
#: within this fraction of its RMS
DIFFERENCE_MATCH = 1e-6
#: a period is "late" when longer than this many times the median period
LATE_FACTOR = 1.25


@dataclass(frozen=True)
class RigProfile:
    """What a log says of its rig (:func:`rig_profile`): per coordinate ``quantum`` [m or rad;
    0: not quantized] and ``velocity_noise`` [the logged rates' high-pass RMS]; ``velocity``
    "difference" (the backward difference of the positions over the logged times) or "other";
    the loop's ``period`` (median) [s], ``late`` (periods over LATE_FACTOR × median) and
    ``longest`` [s]; per input (None without a measured torque) the command-to-torque ``lag``
    [samples], ``gain`` and ``fit`` (the share of the measured torque's variance explained)."""

    quantum: tuple
    velocity: str
    velocity_noise: tuple
    period: float
    late: int
    longest: float
    lag: tuple | None
    gain: tuple | None
    fit: tuple | None

    def rig_table(self, angles) -> dict:
        """The :class:`dipc.rig.Rig` fields measured (a ``[rig]`` table); ``angles`` per
        coordinate (revolute: counts per revolution, else per metre)."""
        counts = [0.0 if q == 0 else (2 * math.pi if a else 1.0) / q
                  for q, a in zip(self.quantum, angles, strict=True)]
        t = {"encoder_counts": counts}
        if self.lag is not None:
            t["compute_delay"] = int(max(self.lag))
        if self.velocity == "difference":
            t["estimator"] = "difference"
        return t


def _quantum(q: np.ndarray) -> float:
    """The step of a quantized signal: the least-squares step of the spacings of its distinct
    values, each a whole number of the smallest; 0 when they are not whole numbers of it."""
    d = np.diff(np.unique(q))
    d = d[d > 1e-12 * max(1.0, float(np.max(np.abs(q))))]
    if d.size == 0:
        return 0.0
    n = np.round(d / d.min())
    step = float(np.sum(n * d) / np.sum(n * n))
    return step if np.max(np.abs(d - n * step)) < 1e-3 * step else 0.0


def _high_pass_rms(v: np.ndarray, width: int = 9) -> float:
    """The RMS of v minus its centred moving average over ``width`` samples."""
    if len(v) <= width:
        return 0.0
    smooth = np.convolve(v, np.ones(width) / width, mode="valid")
    h = width // 2
    return float(np.sqrt(np.mean((v[h:len(v) - h] - smooth) ** 2)))


def _lag_fit(cmd: np.ndarray, meas: np.ndarray) -> tuple[int, float, float]:
    """(lag, gain, share of variance explained) of meas[k] ≈ gain · cmd[k − lag], the lag of
    least squares over :data:`PROFILE_LAGS` (each on the samples every lag can use)."""
    n, top = len(cmd), max(PROFILE_LAGS)
    if n <= top + 2:
        raise field_error(ConfigError, "log samples", n, f"more than {top + 2} for the torque fit")
    y = meas[top:]
    best = None
    for lag in PROFILE_LAGS:
        x = cmd[top - lag:n - lag]
        xx = float(x @ x)
        g = float(x @ y) / xx if xx > 0 else 0.0
        sse = float(np.sum((y - g * x) ** 2))
        if best is None or sse < best[3]:
            best = (lag, g, xx, sse)
    var = float(np.sum((y - y.mean()) ** 2))
    return best[0], best[1], (1.0 - best[3] / var) if var > 0 else 0.0


def _measured_torques(log: RunLog):
    """(commanded, measured) torques of the log's inputs (n, m) each, or None."""
    if not any(k.startswith("tau_meas") for k in log.extra):   # none, or read as the inputs
        return None
    ch = SHIPPED.get(log.plant)
    cols = [i for i, a in enumerate(ch.actuated) if a] if ch is not None and \
        log.inputs.shape[1] != 2 else range(log.inputs.shape[1])
    keys = [f"tau_meas{c + 1}" for c in cols]
    if not all(k in log.extra for k in keys):
        return None
    return log.inputs, np.column_stack([log.extra[k] for k in keys])


def rig_profile(log: RunLog) -> RigProfile:
    """A log's rig, measured (:class:`RigProfile`): each position's encoder step, whether the
    logged rates are the backward difference of the positions, their noise, the loop's period
    and late periods, and (a DFKI log: its measured torque) the command-to-torque lag and gain."""
    pos, vel = log.states[:, 0::2], log.states[:, 1::2]
    steps = log.steps
    diff = np.diff(pos, axis=0) / steps[:, None]
    rms = float(np.sqrt(np.mean(vel[1:] ** 2))) or 1.0
    match = float(np.max(np.abs(vel[1:] - diff))) <= DIFFERENCE_MATCH * rms
    period = float(np.median(steps))
    torques = _measured_torques(log)
    lag = gain = fit = None
    if torques is not None:
        cmd, meas = torques
        lag, gain, fit = zip(*(_lag_fit(cmd[:, j], meas[:, j]) for j in range(cmd.shape[1])),
                             strict=True)
    return RigProfile(
        quantum=tuple(_quantum(pos[:, j]) for j in range(pos.shape[1])),
        velocity="difference" if match else "other",
        velocity_noise=tuple(_high_pass_rms(vel[:, j]) for j in range(vel.shape[1])),
        period=period, late=int(np.sum(steps > LATE_FACTOR * period)), longest=float(steps.max()),
        lag=lag, gain=gain, fit=fit)


def profile_toml(prof: RigProfile, plant, source: str, command: str) -> str:
    """A box/profile TOML of ``plant`` (loads with ``--profile FILE``) holding the rig
    ``prof`` measured, the loop's rate (the median period to 4 significant figures) and, as
    comments, what :class:`dipc.rig.Rig` has no field for."""
    rate = 1.0 / float(f"{prof.period:.4g}")
    q = ", ".join(f"{v:.7g}" for v in prof.quantum)
    lines = [f"# dipc profile of the {plant.name}, measured from the log {source} by:",
             f"#   {command}",
             f"# loop: median period {1e3 * prof.period:.3f} ms, {prof.late} late periods "
             f"(> {LATE_FACTOR:g} × median; the longest {1e3 * prof.longest:.4g} ms)",
             f"# encoder step per coordinate: {q} (m or rad)",
             f"# velocities: {'the backward difference of the positions' if prof.velocity == 'difference' else 'not the backward difference of the positions (estimator left exact)'}"
             f"; high-pass RMS {', '.join(f'{v:.3g}' for v in prof.velocity_noise)}"]
    if prof.lag is None:
        lines.append("# torque: no measured torque in the log (compute_delay not measured)")
    else:
        lines.append("# torque: measured = gain × command lag samples before: lag "
                     + ", ".join(map(str, prof.lag)) + ", gain "
                     + ", ".join(f"{g:.3g}" for g in prof.gain) + ", variance explained "
                     + ", ".join(f"{f:.3f}" for f in prof.fit)
                     + " (dipc.rig.Rig has no actuator gain: not applied)")
    table = {k: [float(f"{c:.7g}") for c in v] if isinstance(v, list) else v
             for k, v in prof.rig_table(plant.state.angles[0::2]).items()}
    desc = f"{Path(source).name} measured: {plant.name} at {rate:g} Hz, " + ", ".join(
        f"{k} = {v}" for k, v in table.items())
    lines += [f"description = {_toml_value(desc)}"]
    if plant.name != "dipc":
        lines.append(f"plant = {_toml_value(plant.name)}")
    lines += ["", "[sim]", f"control_rate = {rate!r}", "", "[rig]"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"
