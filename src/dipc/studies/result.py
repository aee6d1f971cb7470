"""What a study returns and how it shows its progress: shared by the engine and the ROA study
(which the engine runs), so neither imports the other for them."""

from __future__ import annotations

import shutil
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._util.progress import wanted as show_progress  # noqa: F401  (re-exported)
from .spec import StudySpec


@dataclass
class StudyResult:
    out: Path
    spec: StudySpec
    table: object                 # pyarrow.Table (results.parquet)
    n_runs: int
    computed: int                 # runs computed by this call (0: all reused)
    elapsed: float
    summary: dict = field(default_factory=dict)

    @property
    def success_rate(self) -> float:
        if self.table is None or "success" not in self.table.column_names or not self.table.num_rows:
            return float("nan")
        return float(np.mean(self.table.column("success").to_numpy(zero_copy_only=False)))


class _Progress:
    """tqdm on a terminal (runs done, success so far, time left); silent otherwise."""

    def __init__(self, total: int, initial: int, successes: int, enabled: bool, label: str,
                 file=None):
        self.done = initial
        self.ok = successes
        self.bar = None
        if not enabled:
            return
        try:
            from tqdm import tqdm
        except ModuleNotFoundError:  # pragma: no cover - without tqdm: silent
            return
        cols = shutil.get_terminal_size((0, 0)).columns
        self.bar = tqdm(total=total, initial=initial, unit="run", desc=label,
                        dynamic_ncols=cols > 0, ncols=None if cols > 0 else 100,
                        file=sys.stderr if file is None else file, leave=False, smoothing=0.1)
        self._post()

    def _post(self):
        if self.bar is not None and self.done:
            self.bar.set_postfix_str(f"success {100.0 * self.ok / self.done:.1f} %", refresh=False)

    def update(self, n: int, ok: int) -> None:
        self.done += n
        self.ok += ok
        if self.bar is not None:
            self._post()
            self.bar.update(n)

    def close(self):
        if self.bar is not None:
            self.bar.close()
