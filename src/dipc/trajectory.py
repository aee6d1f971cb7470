"""The record of one run: times, states, inputs, modes, events and the scenario that made it.

Saved as NPZ (round-trips exactly) or exported as CSV with a header row. Nothing here plots.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .errors import ConfigError, field_error

STATE_COLUMNS = ("x", "xd", "th1", "th1d", "th2", "th2d")
INPUT_COLUMNS = ("u1", "u2")


class Event(NamedTuple):
    """Something that happened at a time: a mode switch (``name="mode"``), a stop, …"""

    time: float
    name: str
    data: dict


@dataclass
class Trajectory:
    """One run, sampled at the control rate.

    ``t`` (n,) [s]; ``states`` (n, 6) as (x, ẋ, θ1, θ̇1, θ2, θ̇2); ``inputs`` (n, 2) as (u1 [N],
    u2 [N·m]), the inputs applied (held) from ``t[i]`` to ``t[i+1]`` (NaN after a stop);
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
    def final_state(self) -> np.ndarray:
        return self.states[-1].copy()

    def mode_at(self, i: int) -> str:
        return self.mode_names[int(self.modes[i])]

    def events_named(self, name: str) -> list[Event]:
        return [e for e in self.events if e.name == name]

    def mode_switches(self) -> list[Event]:
        return self.events_named("mode")

    def save(self, path, overwrite: bool = False) -> Path:
        """Write an NPZ file (exact round trip). Refuses to overwrite unless ``overwrite``."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_suffix(path.suffix + ".npz") if path.suffix else path.with_suffix(".npz")
        if path.exists() and not overwrite:
            raise field_error(ConfigError, "path", str(path), "a file that does not exist yet (or pass overwrite)")
        meta = {"mode_names": list(self.mode_names), "stop_reason": self.stop_reason,
                "events": [[e.time, e.name, e.data] for e in self.events],
                "scenario": self.scenario}
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez(tmp, t=self.t, states=self.states, inputs=self.inputs, modes=self.modes,
                 meta=np.array(json.dumps(meta, default=_jsonable)))
        os.replace(tmp, path)
        return path

    @classmethod
    def load(cls, path) -> Trajectory:
        """Read a trajectory written by :meth:`save`."""
        path = Path(path)
        if not path.is_file():
            raise field_error(ConfigError, "trajectory", str(path), "an existing .npz file")
        try:
            with np.load(path, allow_pickle=False) as z:
                meta = json.loads(str(z["meta"]))
                return cls(t=z["t"], states=z["states"], inputs=z["inputs"], modes=z["modes"],
                           mode_names=tuple(meta["mode_names"]),
                           events=[Event(float(a), str(b), dict(c)) for a, b, c in meta["events"]],
                           scenario=meta["scenario"], stop_reason=meta["stop_reason"])
        except (KeyError, ValueError, OSError) as exc:
            raise field_error(ConfigError, "trajectory", str(path),
                              f"an NPZ written by dipc ({type(exc).__name__}: {exc})") from None

    def to_csv(self, path, overwrite: bool = False) -> Path:
        """Write t, the six states, the two inputs and the mode name, with a header row."""
        path = Path(path)
        if path.exists() and not overwrite:
            raise field_error(ConfigError, "path", str(path), "a file that does not exist yet (or pass overwrite)")
        header = ",".join(("t",) + STATE_COLUMNS + INPUT_COLUMNS + ("mode",))
        tmp = path.with_name(path.name + ".tmp")
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(header + "\n")
            for i in range(len(self.t)):
                row = [repr(float(self.t[i]))] + [repr(float(v)) for v in self.states[i]]
                row += [repr(float(v)) for v in self.inputs[i]] + [self.mode_at(i)]
                fh.write(",".join(row) + "\n")
        os.replace(tmp, path)
        return path

    def __repr__(self) -> str:
        dur = float(self.t[-1]) if len(self.t) else 0.0
        modes = [e.data.get("mode") for e in self.mode_switches()]
        return (f"Trajectory({len(self)} samples, {dur:.3f} s, stop_reason={self.stop_reason!r}, "
                f"{len(modes)} mode switches, final mode {self.mode_at(-1) if len(self) else None!r})")

    def _repr_html_(self) -> str:
        from .metrics import summary

        m = summary(self)
        rows = "".join(f"<tr><td>{k}</td><td>{_fmt(v)}</td></tr>" for k, v in m.items())
        return f"<b>{repr(self)}</b><table>{rows}</table>"


def _fmt(v):
    if isinstance(v, float):
        return "null" if math.isnan(v) else f"{v:.6g}"
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return str(v)


def _jsonable(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.bool_):
        return bool(o)
    return str(o)
