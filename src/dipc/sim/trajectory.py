"""The record of one run: times, states, inputs, modes, events and the scenario that made it.

Saved as NPZ (round-trips exactly) or exported as CSV with a header row. Nothing here plots.
"""

from __future__ import annotations

import json
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .._util.outdir import as_path, atomic_write
from ..errors import ConfigError, field_error
from ..model import STATE_NAMES

STATE_COLUMNS = STATE_NAMES  # the record's state columns
INPUT_COLUMNS = ("u1", "u2")
_NPZ_KEYS = ("t", "states", "inputs", "modes", "meta")


class Event(NamedTuple):
    """Something that happened at a time: a mode switch (``name="mode"``), a stop, …"""

    time: float
    name: str
    data: dict


@dataclass
class Trajectory:
    """One run, sampled at the control rate.

    ``t`` (n,) [s]; ``states`` (n, 6) as (x, ẋ, θ1, θ̇1, θ2, θ̇2); ``inputs`` (n, 2) as (u1 [N],
    u2 [N·m]), the inputs applied (held) from ``t[i]`` to ``t[i+1]`` (NaN after a stop). A run
    of another plant (:func:`dipc.runs.simulate_plant`) has that plant's columns, named in
    ``scenario`` (``plant``, ``state_names``, ``input_names``: :attr:`state_names`);
    ``modes`` (n,) integer codes into ``mode_names``; ``events`` in time order; ``scenario`` the
    settings that made the run; ``stop_reason`` one of ``duration``, ``non_finite``,
    ``rail_limit``, ``joint1_limit``.
    """

    t: np.ndarray
    states: np.ndarray
    inputs: np.ndarray
    modes: np.ndarray
    mode_names: tuple
    events: list = field(default_factory=list)
    scenario: dict = field(default_factory=dict)
    stop_reason: str = "duration"

    def __len__(self) -> int:
        return len(self.t)

    @property
    def plant(self) -> str:
        """The name of the plant simulated (``"dipc"`` unless the record names another)."""
        return str(self.scenario.get("plant", "dipc"))

    @property
    def state_names(self) -> tuple:
        """The names of the columns of ``states`` (the plant's declared order)."""
        return _names(self.scenario)[0]

    @property
    def input_names(self) -> tuple:
        return _names(self.scenario)[1]

    @property
    def final_state(self) -> np.ndarray:
        return self.states[-1].copy()

    def mode_at(self, i: int) -> str:
        return self.mode_names[int(self.modes[i])]

    def events_named(self, name: str) -> list[Event]:
        return [e for e in self.events if e.name == name]

    def mode_switches(self) -> list[Event]:
        return self.events_named("mode")

    def save(self, path, overwrite: bool = False) -> Path:
        """Write an NPZ file (exact round trip). Refuses to overwrite unless ``overwrite``.

        The file appears only when complete (see :mod:`dipc._outdir`)."""
        path = as_path(path, "path")
        path = path if path.suffix == ".npz" else path.with_suffix(path.suffix + ".npz")
        meta = {"mode_names": list(self.mode_names), "stop_reason": self.stop_reason,
                "events": [[e.time, e.name, e.data] for e in self.events],
                "scenario": self.scenario}
        with atomic_write(path, overwrite) as tmp, open(tmp, "wb") as fh:
            np.savez(fh, t=self.t, states=self.states, inputs=self.inputs, modes=self.modes,
                     meta=np.array(json.dumps(meta, default=_jsonable)))
        return path

    @classmethod
    def load(cls, path) -> Trajectory:
        """Read a trajectory written by :meth:`save`; anything else, damaged or truncated files
        included, is refused with a :class:`dipc.ConfigError` saying what is wrong."""
        path = as_path(path, "trajectory")
        if not path.is_file():
            what = "it is a folder" if path.is_dir() else "no such file"
            raise field_error(ConfigError, "trajectory", str(path),
                              f"an existing .npz file ({what})")

        def bad(why: str) -> ConfigError:
            return field_error(ConfigError, "trajectory", str(path),
                               f"an NPZ written by dipc (Trajectory.save or dipc simulate "
                               f"--out); {why}")

        if path.stat().st_size == 0:
            raise bad("this file is empty (0 bytes)")
        with open(path, "rb") as fh:
            magic = fh.read(4)
        if magic != b"PK\x03\x04":
            looks = " (it looks like text, e.g. JSON or CSV)" if magic.isascii() else ""
            raise bad(f"this file is not an NPZ (zip) archive{looks}")
        try:
            with np.load(path, allow_pickle=False) as z:
                arrays = {k: z[k] for k in _NPZ_KEYS if k in z.files}
        except (zipfile.BadZipFile, EOFError, OSError, ValueError, KeyError, zlib.error) as exc:
            raise bad(f"the file is damaged or truncated ({type(exc).__name__}: {exc})") from None
        missing = [k for k in _NPZ_KEYS if k not in arrays]
        if missing:
            raise bad(f"it has no {', '.join(missing)} array")
        try:
            meta = json.loads(str(arrays.pop("meta")))
            mode_names = tuple(str(m) for m in meta["mode_names"])
            events = [Event(float(a), str(b), dict(c)) for a, b, c in meta["events"]]
            scenario, stop_reason = meta["scenario"], meta["stop_reason"]
        except (KeyError, TypeError, ValueError) as exc:
            raise bad(f"its metadata is damaged ({type(exc).__name__}: {exc})") from None
        if not isinstance(scenario, dict) or not isinstance(stop_reason, str):
            raise bad("its metadata is damaged (scenario must be a table, stop_reason a name)")
        _check_arrays(arrays, mode_names, bad, tuple(map(len, _names(scenario))))
        return cls(mode_names=mode_names, events=events, scenario=scenario,
                   stop_reason=stop_reason, **arrays)

    def to_csv(self, path, overwrite: bool = False) -> Path:
        """Write t, the states, the inputs and the mode name, with a header row (the plant's
        state and input names: x, xd, th1, th1d, th2, th2d, u1, u2 for the DIPC)."""
        path = as_path(path, "path")
        header = ",".join(("t",) + self.state_names + self.input_names + ("mode",))
        with atomic_write(path, overwrite) as tmp, open(tmp, "w", encoding="utf-8") as fh:
            fh.write(header + "\n")
            for i in range(len(self.t)):
                row = [repr(float(self.t[i]))] + [repr(float(v)) for v in self.states[i]]
                row += [repr(float(v)) for v in self.inputs[i]] + [self.mode_at(i)]
                fh.write(",".join(row) + "\n")
        return path

    def __repr__(self) -> str:
        dur = float(self.t[-1]) if len(self.t) else 0.0
        modes = [e.data.get("mode") for e in self.mode_switches()]
        return (f"Trajectory({len(self)} samples, {dur:.3f} s, stop_reason={self.stop_reason!r}, "
                f"{len(modes)} mode switches, final mode {self.mode_at(-1) if len(self) else None!r})")

    def _repr_html_(self) -> str:
        """The record's own facts for a notebook: its mode switches and final state (the
        metrics are :func:`dipc.metrics.summary`'s: a record does not import its analysis)."""
        rows = "".join(f"<tr><td>{e.time:.3f} s</td><td>{e.data.get('mode')}</td></tr>"
                       for e in self.mode_switches())
        final = ", ".join(f"{n} = {v:.4g}" for n, v in zip(self.state_names, self.states[-1], strict=True)) \
            if len(self) else "—"
        return (f"<b>{repr(self)}</b><table><tr><th>t</th><th>mode entered</th></tr>{rows}</table>"
                f"<p>final state: {final}</p>")


def mode_label(names, code) -> str:
    """The name of mode ``code`` among ``names``; ``"init"`` for -1 (before the first sample's
    mode) or a code without a name."""
    code = int(code)
    return names[code] if 0 <= code < len(names) else "init"


def _names(scenario: dict) -> tuple[tuple, tuple]:
    """The state and input column names of a record: its plant's (a run of another plant
    records them), else the DIPC's."""
    st, inp = scenario.get("state_names"), scenario.get("input_names")
    if isinstance(st, list) and isinstance(inp, list) and all(isinstance(x, str) for x in st + inp):
        return tuple(st), tuple(inp)
    return STATE_COLUMNS, INPUT_COLUMNS


def _check_arrays(a: dict, mode_names: tuple, bad, widths: tuple = (6, 2)) -> None:
    """Shapes and types of the arrays of a loaded trajectory (what every reader relies on)."""
    t, states, inputs, modes = a["t"], a["states"], a["inputs"], a["modes"]
    for name, arr, kinds in (("t", t, "f"), ("states", states, "f"), ("inputs", inputs, "f"),
                             ("modes", modes, "iu")):
        if arr.dtype.kind not in kinds:
            raise bad(f"its {name} array holds {arr.dtype} values, not "
                      f"{'integers' if name == 'modes' else 'floating-point numbers'}")
    if t.ndim != 1 or t.size == 0:
        raise bad(f"its t array must be one-dimensional with at least one sample (shape {t.shape})")
    n = t.size
    for name, arr, shape in (("states", states, (n, widths[0])), ("inputs", inputs, (n, widths[1])),
                             ("modes", modes, (n,))):
        if arr.shape != shape:
            raise bad(f"its {name} array has shape {arr.shape}, not {shape} for {n} samples of t")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        raise bad("its times t are not finite and in increasing order")
    if modes.size and (modes.min() < -1 or modes.max() >= len(mode_names)):
        raise bad(f"its modes must be codes in [-1, {len(mode_names) - 1}] into its "
                  f"{len(mode_names)} mode names")


def _jsonable(o):
    return o.tolist() if isinstance(o, (np.ndarray, np.floating, np.integer, np.bool_)) else str(o)
