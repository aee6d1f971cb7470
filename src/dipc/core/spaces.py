"""State and input spaces: what each entry of a plant's arrays is."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Space:
    """Names, symbols and units of a plant's state or input entries, which entries are angles,
    and (for a state space) the target state with the tolerances of a successful run.

    A run succeeds when it lasts its whole duration and its final state is within ``tol[j]`` of
    ``target[j]`` for every entry j (angle errors wrapped to (−π, π]).
    """

    names: tuple[str, ...]
    units: tuple[str, ...]
    symbols: tuple[str, ...] = ()
    angles: tuple[bool, ...] = ()
    target: tuple[float, ...] = ()
    tol: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        n = len(self.names)
        empty = {"symbols": self.names, "angles": (False,) * n, "target": (0.0,) * n,
                 "tol": (math.inf,) * n}   # what a field left empty means
        for name in ("units", "symbols", "angles", "target", "tol"):
            v = getattr(self, name)
            if not v and name in empty:
                object.__setattr__(self, name, empty[name])
            elif len(v) != n:
                raise ValueError(f"Space.{name} has {len(v)} entries for {n} names")

    def __len__(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        return self.names.index(name)

    def table(self) -> list[tuple[str, str, str]]:
        """(name, symbol, unit) rows, for docs and `dipc info`."""
        return list(zip(self.names, self.symbols, self.units, strict=True))
