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

from .errors import ConfigError, field_error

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


def _open_text(path: Path):
    try:
        if path.suffix == ".gz":
            return io.TextIOWrapper(gzip.open(path, "rb"), encoding="utf-8-sig", newline="")
        return open(path, encoding="utf-8-sig", newline="")
    except IsADirectoryError:
        raise ConfigError(f"LOG = {str(path)!r}: must be a CSV file, not a folder") from None
    except OSError as exc:
        raise ConfigError(f"LOG = {str(path)!r}: must be a readable CSV file ({exc})") from None


def _read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    """(header, rows as floats; NaN for an empty or non-numeric cell)."""
    with _open_text(path) as fh:
        try:
            reader = csv.reader(fh)
            header = [h.strip() for h in next(reader, [])]
            rows = []
            for line, row in enumerate(reader, start=2):
                if not row or all(not v.strip() for v in row):
                    continue
                if len(row) != len(header):
                    raise ConfigError(f"{path} line {line}: {len(row)} values: must have "
                                      f"{len(header)}, one per column of the header")
                rows.append([_number(v) for v in row])
        except (UnicodeDecodeError, csv.Error, EOFError, OSError, gzip.BadGzipFile) as exc:
            raise ConfigError(f"{path}: not a (gzip) text CSV file ({exc})") from None
    if not header:
        raise ConfigError(f"{path}: empty: must start with a header line")
    if not rows:
        raise ConfigError(f"{path}: no data: must have rows after the header line")
    return header, np.array(rows, dtype=np.float64)


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        return math.nan


def _checked(path, names, t, states, inputs, first_line: int = 2) -> None:
    """t increasing; every state finite; every input finite but the last row's."""
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise field_error(ConfigError, f"{path} line {bad[0] + first_line}: t", t[bad[0]],
                          "a finite number [s]")
    step = np.diff(t)
    if np.any(step <= 0):
        k = int(np.flatnonzero(step <= 0)[0]) + 1
        raise field_error(ConfigError, f"{path} line {k + first_line}: t", float(t[k]),
                          f"greater than the previous line's t = {float(t[k - 1])!r}")
    for block, cols in ((states, names[0]), (inputs[:-1], names[1])):
        bad = np.argwhere(~np.isfinite(block))
        if bad.size:
            i, j = bad[0]
            raise field_error(ConfigError, f"{path} line {i + first_line}: {cols[j]}",
                              float(block[i, j]), "a finite number")
    if len(t) < 2:
        raise field_error(ConfigError, f"{path}: samples", len(t), "at least 2")


def read_dfki(path, torque: str = "commanded") -> RunLog:
    """DFKI's ``trajectory.csv`` (gzip allowed) as the double_pendulum's log (module
    docstring); ``torque`` "commanded" (``tau_con``) or "measured" (``tau_meas``)."""
    path = Path(path)
    return _dfki_log(path, *_read_csv(path), torque)


def _dfki_log(path: Path, header: list, a: np.ndarray, torque: str) -> RunLog:
    if torque not in TORQUES:
        raise field_error(ConfigError, "torque", torque, "one of " + ", ".join(TORQUES))
    missing = [c for c in DFKI_COLUMNS if c not in header]
    if missing:
        raise ConfigError(f"{path}: column {missing[0]!r} missing: a DFKI trajectory.csv has "
                          f"{', '.join(DFKI_COLUMNS)}")
    col = {c: a[:, header.index(c)] for c in DFKI_COLUMNS}
    states = np.column_stack([col["pos_meas1"] - 0.5 * math.pi, col["vel_meas1"],
                              col["pos_meas2"], col["vel_meas2"]])
    key, other = TORQUES[torque], TORQUES["measured" if torque == "commanded" else "commanded"]
    inputs = np.column_stack([col[f"{key}1"], col[f"{key}2"]])
    _checked(path, (("pos_meas1", "vel_meas1", "pos_meas2", "vel_meas2"),
                    (f"{key}1", f"{key}2")), col["time"], states, inputs)
    extra = {f"{other}{i}": col[f"{other}{i}"] for i in (1, 2)}
    return RunLog(col["time"].copy(), states, inputs, "double_pendulum", str(path), extra)


def read_log(path, plant, torque: str = "commanded") -> RunLog:
    """A log of ``plant`` (a :class:`dipc.core.plant.Plant`): dipc's CSV format (module
    docstring), a run's ``trajectory.npz``, or DFKI's ``trajectory.csv`` (recognized by its
    ``pos_meas1`` column; for the two-link arm and its variants, ``torque`` as in
    :func:`read_dfki`)."""
    path = Path(path)
    if path.suffix == ".npz":
        return _from_trajectory(path, plant)
    header, a = _read_csv(path)
    if "pos_meas1" in header:
        return _to_variant(_dfki_log(path, header, a, torque), plant)
    names, inputs = plant.state.names, plant.inputs.names
    need = ["t"] + [n for n in names if not n.endswith("d")] + list(inputs)
    missing = [c for c in need if c not in header]
    if missing:
        raise ConfigError(f"{path}: column {missing[0]!r} missing: a log of {plant.name} has "
                          f"t, {', '.join(names)} (rates optional) and {', '.join(inputs)}")
    t = a[:, header.index("t")]
    states = np.empty((len(t), len(names)))
    for j, n in enumerate(names):
        if n in header:
            states[:, j] = a[:, header.index(n)]
    u = np.column_stack([a[:, header.index(c)] for c in inputs])
    pos = [j for j, n in enumerate(names) if n not in header]
    _checked(path, ([n for n in names if n in header], inputs), t,
             states[:, [j for j in range(len(names)) if j not in pos]], u)
    for j in pos:   # a rate not logged: central differences of its coordinate
        states[:, j] = np.gradient(states[:, j - 1], t)
    return RunLog(t, states, u, plant.name, str(path))


def _to_variant(log: RunLog, plant) -> RunLog:
    """A double_pendulum log as one of its actuation variants' (its driven joints' torques)."""
    from .plants.chain import SHIPPED

    ch = SHIPPED.get(plant.name)
    if ch is None or ch.params_file != "double_pendulum":
        raise field_error(ConfigError, "plant", plant.name, "the two-link arm for a DFKI log: "
                          "double_pendulum, pendubot or acrobot")
    cols = [i for i, a in enumerate(ch.actuated) if a]
    return RunLog(log.t, log.states, log.inputs[:, cols], plant.name, log.source, log.extra)


def _from_trajectory(path: Path, plant) -> RunLog:
    from .trajectory import Trajectory

    tr = Trajectory.load(path)
    if tr.plant != plant.name:
        raise field_error(ConfigError, "plant", plant.name, f"the record's ({tr.plant!r})")
    _checked(path, (tr.state_names, tr.input_names), tr.t, tr.states, tr.inputs, first_line=0)
    return RunLog(tr.t, tr.states, tr.inputs, plant.name, str(path))
