"""The study's output folder: one Parquet part per finished chunk, then one consolidated table.

Layout of ``OUT/``::

    study.toml          the study file as given (its text is also in the Parquet metadata)
    manifest.json       study hash, name, kind, package version, runs, chunks
    parts/NAME.parquet  one per finished chunk, written to a temporary name then renamed
    results.parquet     every run, one row each, sorted by run (written the same way)
    report.md, figures/ the summary

Nothing is ever half-written: every file is written to ``*.tmp`` and moved into place with
``os.replace`` (atomic on one file system), so an interrupted study leaves only complete parts
(and maybe a stray ``*.tmp``, removed on the next start). The folder belongs to one study: a
different study file (another hash) is refused unless ``force`` discards the old results.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np

from ..errors import ConfigError

META_STUDY = b"dipc.study"
META_VERSION = b"dipc.version"
META_HASH = b"dipc.study_hash"
META_NAME = b"dipc.study_name"
META_KIND = b"dipc.study_kind"


def _pa():
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ModuleNotFoundError:
        raise ConfigError("studies need pyarrow: pip install 'dipc[studies]'") from None
    return pa, pq


def version() -> str:
    from .. import __version__

    return __version__


def to_table(columns: dict, metadata: dict | None = None):
    """A pyarrow Table from NumPy columns (object/str arrays become strings)."""
    pa, _ = _pa()
    arrays, names = [], []
    for k, v in columns.items():
        a = np.asarray(v)
        if a.dtype.kind in "OU":
            arrays.append(pa.array(a.astype(str).tolist(), type=pa.string()))
        else:
            arrays.append(pa.array(a))
        names.append(k)
    table = pa.Table.from_arrays(arrays, names=names)
    if metadata:
        table = table.replace_schema_metadata(metadata)
    return table


def write_table_atomic(table, path: Path) -> Path:
    _, pq = _pa()
    path = Path(path)
    tmp = path.with_name(path.name + f".{os.getpid()}.tmp")
    pq.write_table(table, tmp)
    with open(tmp, "rb") as fh:  # the data is on disk before the name says it is finished
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    return path


def write_text_atomic(path: Path, text: str) -> Path:
    path = Path(path)
    tmp = path.with_name(path.name + f".{os.getpid()}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
    return path


def read_table(path):
    """The results table of a study (a folder or a .parquet file) as a pyarrow Table."""
    _, pq = _pa()
    p = Path(path)
    if p.is_dir():
        p = p / "results.parquet"
    if not p.is_file():
        raise ConfigError(f"results = {str(p)!r}: must be an existing results.parquet "
                          "(run the study first)")
    return pq.read_table(p)


class StudyStore:
    """The output folder of one study."""

    def __init__(self, out, spec):
        self.root = Path(out)
        self.spec = spec
        self.parts = self.root / "parts"
        self.results = self.root / "results.parquet"
        self.manifest_path = self.root / "manifest.json"

    # -- opening ----------------------------------------------------------------------------
    def open(self, force: bool = False, extra: dict | None = None) -> bool:
        """Create or reopen the folder. Returns True when earlier results are reused.

        Raises ConfigError if the folder holds another study's results (unless ``force``).
        """
        if self.root.exists() and not self.root.is_dir():
            raise ConfigError(f"out = {str(self.root)!r}: must be a folder (it is a file)")
        old = self.manifest()
        if old is None and self.root.is_dir() and any(self.root.iterdir()) and not force:
            if (self.root / "parts").exists() or self.results.exists():
                raise ConfigError(f"out = {str(self.root)!r}: holds study results without a "
                                  "manifest.json: must be a new folder, or pass --force to "
                                  "discard them")
        reuse = old is not None and old.get("study_hash") == self.spec.hash
        if old is not None and not reuse:
            if not force:
                raise ConfigError(
                    f"out = {str(self.root)!r}: holds results of a different study file "
                    f"(study hash {old.get('study_hash', '?')[:12]}, this file "
                    f"{self.spec.short_hash}): must be a new folder, or pass --force to "
                    "discard the old results")
        if force:  # start over: whatever the folder held goes
            self.clear()
            old, reuse = None, False
        self.root.mkdir(parents=True, exist_ok=True)
        self.parts.mkdir(exist_ok=True)
        for tmp in list(self.parts.glob("*.tmp")) + list(self.root.glob("*.tmp")):
            try:
                tmp.unlink()
            except OSError:
                pass
        man = {"study_hash": self.spec.hash, "name": self.spec.name, "kind": self.spec.kind,
               "dipc_version": version(), "source": self.spec.source}
        if extra:
            man.update(extra)
        if old != man:
            write_text_atomic(self.manifest_path, json.dumps(man, indent=2) + "\n")
        if not (self.root / "study.toml").exists() or not reuse:
            write_text_atomic(self.root / "study.toml", self.spec.text)
        return reuse

    def clear(self) -> None:
        for name in ("parts", "figures"):
            if (self.root / name).is_dir():
                shutil.rmtree(self.root / name)
        for name in ("results.parquet", "manifest.json", "report.md", "study.toml", "roa.json"):
            if (self.root / name).exists():
                (self.root / name).unlink()

    def manifest(self) -> dict | None:
        try:
            return json.loads(self.manifest_path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None

    # -- parts ------------------------------------------------------------------------------
    def metadata(self) -> dict:
        return {META_STUDY: self.spec.text.encode(), META_VERSION: version().encode(),
                META_HASH: self.spec.hash.encode(), META_NAME: self.spec.name.encode(),
                META_KIND: self.spec.kind.encode()}

    def part_path(self, name: str) -> Path:
        return self.parts / f"{name}.parquet"

    def write_part(self, name: str, columns: dict) -> Path:
        return write_table_atomic(to_table(columns, self.metadata()), self.part_path(name))

    def read_part(self, name: str, expect_rows: int | None = None):
        """A finished part, or None when it is missing, unreadable or of another study."""
        _, pq = _pa()
        p = self.part_path(name)
        if not p.is_file():
            return None
        try:
            t = pq.read_table(p)
        except Exception:  # a damaged file (e.g. a disk that filled up): redo the chunk
            try:
                p.unlink()
            except OSError:
                pass
            return None
        meta = t.schema.metadata or {}
        if meta.get(META_HASH) != self.spec.hash.encode() or (
                expect_rows is not None and t.num_rows != expect_rows):
            return None
        return t

    def finished(self) -> set[str]:
        return {p.name[:-len(".parquet")] for p in self.parts.glob("*.parquet")}

    def consolidate(self, names: list[str], sort_by: str | None = "run"):
        """Concatenate the parts into results.parquet (atomically) and return the table."""
        pa, _ = _pa()
        tables = []
        for n in names:
            t = self.read_part(n)
            if t is None:
                raise ConfigError(f"part {n!r} of {str(self.root)!r} is missing or damaged: "
                                  "run the study again to redo it")
            tables.append(t.replace_schema_metadata(None))
        table = pa.concat_tables(tables, promote_options="default") if tables else None
        if table is None:
            return None
        if sort_by and sort_by in table.column_names:
            table = table.sort_by(sort_by)
        table = table.replace_schema_metadata(self.metadata())
        write_table_atomic(table, self.results)
        return table


def tables_equal(a, b, check_metadata: bool = True) -> bool:
    """Same columns, same values run for run (NaN equals NaN), and the same metadata."""
    if a is None or b is None:
        return a is b
    if a.column_names != b.column_names or a.num_rows != b.num_rows:
        return False
    if not a.schema.equals(b.schema, check_metadata=check_metadata):
        return False
    for name in a.column_names:
        x = a.column(name).to_numpy(zero_copy_only=False)
        y = b.column(name).to_numpy(zero_copy_only=False)
        if x.dtype.kind == "f":
            if not np.array_equal(x, y, equal_nan=True):
                return False
        elif not np.array_equal(x, y):
            return False
    return True
