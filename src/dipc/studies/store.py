"""The study's output folder: one Parquet part per finished chunk, then one consolidated table.

Layout of ``OUT/``::

    study.toml          the study file as given (its text is also in the Parquet metadata)
    manifest.json       study hash, name, kind, package version, runs, chunks
    parts/NAME.parquet  one per finished chunk, written to a temporary name then renamed
    results.parquet     every run, one row each, sorted by run (written the same way)
    report.md, summary.json, figures/   the summary

Nothing is ever half-written: every file is written under a temporary name of its own and
moved into place in one step (:mod:`dipc._outdir`), so an interrupted study leaves only complete
parts (and maybe a stray temporary file, removed on the next start). A running study holds the
folder's lock (``.dipc-lock``): a second study or command on the same folder is refused.

The folder belongs to one study: a different study file (another hash) is refused unless
``force`` discards the old results, and a non-empty folder that is not a study's (no
manifest.json) is refused unless ``force``. A study only ever deletes what it wrote: the
manifest lists the files it wrote (``files``), and its parts carry its metadata.
"""

from __future__ import annotations

import contextlib
import json
from pathlib import Path

import numpy as np

from .. import _outdir
from .._version import __version__
from ..errors import ConfigError

META_STUDY = b"dipc.study"
META_VERSION = b"dipc.version"
META_HASH = b"dipc.study_hash"
META_NAME = b"dipc.study_name"
META_KIND = b"dipc.study_kind"
META_VERSIONS = b"dipc.versions"   # every dipc version that computed rows of the table


def _pa():
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ModuleNotFoundError:
        raise ConfigError("studies need pyarrow: pip install 'dipc[studies]'") from None
    return pa, pq


def version() -> str:
    return __version__


#: the files a study writes at the top of its folder (a folder of dipc 0.1 kept no list)
STUDY_FILES = ("manifest.json", "study.toml", "results.parquet", "roa.json", "report.md",
               "summary.json")


def write_table_atomic(table, path: Path, record: bool = True) -> Path:
    """Write a Parquet file in one step (flushed to disk first); listed in the study's
    manifest when ``record`` and the folder is a study's."""
    _, pq = _pa()
    path = Path(path)
    with _outdir.atomic_write(path, overwrite=True, fsync=True) as tmp:
        pq.write_table(table, tmp)
    if record:
        record_written(path)
    return path


def write_text_atomic(path: Path, text: str) -> Path:
    """Write a text file in one step; listed in the study's manifest (if it is a study's)."""
    refuse_unlisted(path)
    path = _outdir.write_text(path, text, overwrite=True)
    record_written(path)
    return path


def refuse_unlisted(path: Path) -> None:
    """Refuse to replace a file in a study folder that its manifest does not list as the
    study's (a user's own ``figures/x.png`` of the same name as a report figure)."""
    path = Path(path)
    root, man, rel = _listing(path)
    if man is None or not isinstance(man.get("files"), list):
        return  # not a study folder's file, or dipc 0.1's folder (it kept no list)
    if (path.exists() or path.is_symlink()) and rel not in written_files(man):
        raise ConfigError(f"out = {str(root)!r}: holds {rel}, which no study wrote: move it "
                          "away or choose another folder (a study never replaces files it did "
                          "not write)")


def save_figure(fig, path: Path, **kw) -> str:
    """Save a report figure in one step (listed in the manifest); returns its file name."""
    path = Path(path)
    refuse_unlisted(path)
    with _outdir.atomic_write(path, overwrite=True) as tmp:
        fig.savefig(tmp, format=path.suffix[1:].lower(), **kw)
    record_written(path)
    return path.name


def _listing(path: Path) -> tuple:
    """(study folder, its manifest, the file's name in it) of a written file: the folder is
    the file's, or the one above figures/; (None, None, None) if there is no readable one."""
    for root in (path.parent, path.parent.parent if path.parent.name == "figures" else None):
        if root is not None and (root / "manifest.json").is_file():
            man, rel = _read_manifest(root), path.relative_to(root).as_posix()
            return (root, man, rel) if man is not None else (None, None, None)
    return None, None, None


def _read_manifest(root: Path) -> dict | None:
    try:
        man = json.loads((root / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return man if isinstance(man, dict) else None


def written_files(man: dict | None) -> list[str]:
    """The files (relative to the folder) the study of manifest ``man`` wrote."""
    if not man:
        return []
    files = man.get("files")
    if isinstance(files, list):
        return [str(f) for f in files]
    return list(STUDY_FILES)  # dipc 0.1 kept no list: its fixed files, not its figures


def record_written(path) -> None:
    """Add ``path`` to the list of files its study folder's manifest says the study wrote."""
    root, man, rel = _listing(Path(path))
    if man is None or rel == "manifest.json":
        return
    files = written_files(man)
    if rel not in files:
        _write_manifest(root / "manifest.json", {**man, "files": files + [rel]})


def _write_manifest(path: Path, man: dict) -> None:
    _outdir.write_text(path, json.dumps(man, indent=2) + "\n", overwrite=True)


def remove_written(root, under: str = "") -> None:
    """Delete the files the study in ``root`` wrote whose names start with ``under`` (e.g.
    ``"figures/"``), and drop them from its manifest; nothing else is touched."""
    root = Path(root)
    man = _read_manifest(root)
    if man is None:
        return
    files = written_files(man)
    gone = [f for f in files if f.startswith(under) and f != "manifest.json"]
    for f in gone:
        _unlink_inside(root, f)
    if under and (root / under).is_dir():
        with contextlib.suppress(OSError):
            (root / under).rmdir()  # only if empty
    if gone:
        _write_manifest(root / "manifest.json",
                        {**man, "files": [f for f in files if f not in gone]})


def _unlink_inside(root: Path, rel: str) -> None:
    """Delete the file ``root/rel`` — only a file, and only one inside ``root``."""
    p = root / rel
    if p.is_file() and not p.is_symlink() and p.resolve().is_relative_to(root.resolve()):
        with contextlib.suppress(OSError):
            p.unlink()


def read_table(path):
    """The results table of a study (a folder or a .parquet file) as a pyarrow Table."""
    _, pq = _pa()
    p = Path(path)
    if p.is_dir():
        p = p / "results.parquet"
    if not p.is_file():
        raise ConfigError(f"results = {str(p)!r}: must be an existing results.parquet "
                          "(run the study first)")
    try:
        return pq.read_table(p)
    except Exception as exc:  # noqa: BLE001 - pyarrow's ArrowInvalid, OSError, …: a damaged file
        raise ConfigError(f"results = {str(p)!r}: is damaged ({type(exc).__name__}: "
                          f"{_one_line(exc)}): run the study again with the same folder (not "
                          "--report-only) to rebuild it from its parts") from None


def read_json(path) -> dict:
    """A JSON file of a study folder (e.g. roa.json); missing or damaged: a ConfigError."""
    p = Path(path)
    try:
        return json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{p.name} = {str(p)!r}: must exist (run the study first)") from None
    except (OSError, ValueError) as exc:
        raise ConfigError(f"{p.name} = {str(p)!r}: is damaged ({_one_line(exc)}): run the study "
                          "again with the same folder (not --report-only) to rebuild it") from None


def _one_line(exc) -> str:
    return " ".join(str(exc).split())[:200]


def _is_study_part(path: Path) -> bool:
    """A Parquet file a study wrote (it carries the study's metadata)."""
    _, pq = _pa()
    try:
        return META_STUDY in (pq.read_schema(path).metadata or {})
    except Exception:  # noqa: BLE001 - unreadable: not provably the study's, so it stays
        return False


class StudyStore:
    """The output folder of one study."""

    def __init__(self, out, spec, allow_other_version: bool = False):
        self.root = Path(out)
        self.spec = spec
        self.allow_other_version = allow_other_version
        self.parts = self.root / "parts"
        self.results = self.root / "results.parquet"
        self.manifest_path = self.root / "manifest.json"

    # -- opening ----------------------------------------------------------------------------
    def open(self, force: bool = False, extra: dict | None = None) -> bool:
        """Create or reopen the folder. Returns True when earlier results are reused.

        Raises ConfigError if the folder holds another study's results, has a damaged
        manifest, or is a non-empty folder that is not a study's (unless ``force``). Call it
        with the folder locked (:func:`dipc._outdir.folder_lock`).
        """
        if self.root.exists() and not self.root.is_dir():
            raise ConfigError(f"out = {str(self.root)!r}: must be a folder (it is a file)")
        for sub in (self.parts, self.root / "figures"):  # never written through a link
            _outdir.refuse_links_below_lock(sub, "out")
        damaged = False
        try:
            old = self.manifest()
        except ConfigError:
            if not force:
                raise
            old, damaged = None, True
        if old is None and self.root.is_dir() and not force:
            foreign = sorted(p.name for p in self.root.iterdir() if not _outdir.is_own_file(p.name))
            if foreign:
                more = f" and {len(foreign) - 3} more" if len(foreign) > 3 else ""
                raise ConfigError(
                    f"out = {str(self.root)!r}: is not a study's folder (it has no manifest.json "
                    f"but holds {', '.join(foreign[:3])}{more}): must be a new or empty folder, "
                    "or pass --force to write the study into it (a study never deletes files it "
                    "did not write)")
        reuse = old is not None and old.get("study_hash") == self.spec.hash
        if reuse and not force:
            extra = dict(extra or {}, **self._check_version(old))
        if old is not None and not reuse and not force:
            raise ConfigError(
                f"out = {str(self.root)!r}: holds results of a different study file "
                f"(study hash {str(old.get('study_hash', '?'))[:12]}, this file "
                f"{self.spec.short_hash}): must be a new folder, or pass --force to "
                "discard the old results")
        if not reuse:  # a study never replaces a file it did not write, not with --force
            self._refuse_users_files(written_files(old) if not damaged else list(STUDY_FILES))
        if force:  # start over: what the study wrote goes, nothing else
            self.clear()
            old, reuse = None, False
        self.root.mkdir(parents=True, exist_ok=True)
        self.parts.mkdir(exist_ok=True)
        _outdir.remove_temps(self.root)  # leftovers of an interrupted study (we hold the lock)
        _outdir.remove_temps(self.parts)
        files = written_files(old) if reuse else []
        man = {"study_hash": self.spec.hash, "name": self.spec.name, "kind": self.spec.kind,
               "dipc_version": version(), "source": self.spec.source, **(extra or {}),
               "files": list(dict.fromkeys(["manifest.json", "study.toml"] + files))}
        if old != man:
            _write_manifest(self.manifest_path, man)
        if not (self.root / "study.toml").exists() or not reuse:
            write_text_atomic(self.root / "study.toml", self.spec.text)
        return reuse

    def _refuse_users_files(self, ours: list[str]) -> None:
        """Refuse a folder holding, under a name the study writes, a file it did not write
        (``ours``: what the folder's manifest says it wrote)."""
        if not self.root.is_dir():
            return
        clash = [n for n in STUDY_FILES if n not in ours
                 and ((self.root / n).exists() or (self.root / n).is_symlink())]
        if self.parts.is_dir() and any(not _is_study_part(p) for p in self.parts.iterdir()
                                       if not _outdir.is_temp(p)):
            clash.append("parts/ (files no study wrote)")
        if clash:
            more = f" and {len(clash) - 3} more" if len(clash) > 3 else ""
            raise ConfigError(
                f"out = {str(self.root)!r}: holds {', '.join(clash[:3])}{more}, which no study "
                f"wrote: move {'it' if len(clash) == 1 else 'them'} away or choose another "
                "folder (a study never replaces files it did not write, not with --force either)")

    def _check_version(self, old: dict) -> dict:
        """Results of another dipc version are not mixed with this one's unless asked
        (``allow_other_version``); returns the manifest entry listing every version mixed."""
        versions = old.get("dipc_versions") or [old.get("dipc_version", "unknown")]
        mine = version()
        if set(versions) <= {mine} or not (self.parts.is_dir() and any(self.parts.iterdir())
                                           or self.results.exists()):
            return {}
        if not self.allow_other_version:
            others = ", ".join(v for v in versions if v != mine)
            raise ConfigError(
                f"out = {str(self.root)!r}: holds results computed by dipc {others}, this is "
                f"dipc {mine}: must be a new folder, or pass --allow-other-version to reuse "
                "them (the table then lists both versions) or --force to discard them")
        return {"dipc_versions": sorted(set(versions) | {mine})}

    def clear(self) -> None:
        """Delete what the study in this folder wrote (its listed files and its parts), and
        nothing else; a damaged manifest lists nothing, so then only the parts go."""
        man = _read_manifest(self.root)
        for rel in written_files(man):
            _unlink_inside(self.root, rel)
        for p in self.parts.glob("*.parquet"):   # (none when there is no parts/)
            if _is_study_part(p):
                with contextlib.suppress(OSError):
                    p.unlink()
        for sub in (self.parts, self.root / "figures"):
            with contextlib.suppress(OSError):
                sub.rmdir()  # only if empty

    def manifest(self) -> dict | None:
        """The folder's manifest; None if it has none. A damaged one raises ConfigError (it is
        not the same as none: the folder is a study's)."""
        try:
            text = self.manifest_path.read_text(encoding="utf-8")
        except FileNotFoundError:
            return None
        except (OSError, UnicodeDecodeError) as exc:
            why = getattr(exc, "strerror", None) or exc
            return self._damaged(f"unreadable: {why}")
        try:
            man = json.loads(text)
        except ValueError as exc:
            return self._damaged(f"not valid JSON: {exc}")
        if not isinstance(man, dict) or not isinstance(man.get("study_hash"), str):
            return self._damaged("no study_hash")
        return man

    def _damaged(self, why: str):
        raise ConfigError(f"out = {str(self.root)!r}: its manifest.json is damaged ({why}): "
                          "restore it, or pass --force to start the study over (only the files "
                          "and parts the study wrote are deleted)")

    # -- parts ------------------------------------------------------------------------------
    def metadata(self) -> dict:
        return {META_STUDY: self.spec.text.encode(), META_VERSION: version().encode(),
                META_HASH: self.spec.hash.encode(), META_NAME: self.spec.name.encode(),
                META_KIND: self.spec.kind.encode()}

    def part_path(self, name: str) -> Path:
        return self.parts / f"{name}.parquet"

    def write_part(self, name: str, columns: dict) -> Path:
        """NumPy columns (object/str arrays become strings) as a part with the study's
        metadata; parts are known by their metadata, not listed (there may be thousands)."""
        pa, _ = _pa()
        arrays = [pa.array(a.astype(str).tolist(), type=pa.string()) if a.dtype.kind in "OU"
                  else pa.array(a) for a in map(np.asarray, columns.values())]
        table = pa.Table.from_arrays(arrays, names=list(columns))
        return write_table_atomic(table.replace_schema_metadata(self.metadata()),
                                  self.part_path(name), record=False)

    def read_part(self, name: str, expect_rows: int | None = None):
        """A finished part, or None when it is missing, unreadable or of another study."""
        _, pq = _pa()
        p = self.part_path(name)
        if not p.is_file():
            return None
        try:
            t = pq.read_table(p)
        except Exception:  # a damaged file (e.g. a disk that filled up): redo the chunk
            with contextlib.suppress(OSError):
                p.unlink()
            return None
        ours = (t.schema.metadata or {}).get(META_HASH) == self.spec.hash.encode()
        return t if ours and expect_rows in (None, t.num_rows) else None

    def finished(self) -> set[str]:
        return {p.name[:-len(".parquet")] for p in self.parts.glob("*.parquet")}

    def consolidate(self, names: list[str], sort_by: str | None = "run"):
        """Concatenate the parts into results.parquet (atomically) and return the table."""
        pa, _ = _pa()
        tables, versions = [], set()
        for n in names:
            t = self.read_part(n)
            if t is None:
                raise ConfigError(f"part {n!r} of {str(self.root)!r} is missing or damaged: "
                                  "run the study again to redo it")
            versions.add((t.schema.metadata or {}).get(META_VERSION, b"unknown"))
            tables.append(t.replace_schema_metadata(None))
        if not tables:
            return None
        table = pa.concat_tables(tables, promote_options="default")
        if sort_by and sort_by in table.column_names:
            table = table.sort_by(sort_by)
        table = table.replace_schema_metadata(
            {**self.metadata(), META_VERSIONS: b",".join(sorted(versions))})
        write_table_atomic(table, self.results)
        return table


def tables_equal(a, b, check_metadata: bool = True) -> bool:
    """Same columns, same values run for run (NaN equals NaN), and the same metadata."""
    if a is None or b is None:
        return a is b
    if a.num_rows != b.num_rows or not a.schema.equals(b.schema, check_metadata=check_metadata):
        return False   # (equal schemas: the same column names and types, in the same order)
    for name in a.column_names:
        x = a.column(name).to_numpy(zero_copy_only=False)
        y = b.column(name).to_numpy(zero_copy_only=False)
        if not np.array_equal(x, y, equal_nan=x.dtype.kind == "f"):
            return False
    return True
