"""Output files and folders: written whole or not at all, never clobbered unasked, one writer
per folder.

Every file dipc writes goes through :func:`atomic_write`: the content goes to a temporary name
unique to this process and call (``.NAME.PID-RANDOM.tmp``, hidden, next to the target) and is
then published under its real name in one step. Without ``overwrite`` the publishing is a hard
link, which fails if the name appeared meanwhile, so even two processes racing for one name
never replace each other's file; with ``overwrite`` it is ``os.replace``. Either way a reader
sees the old file or the new one, never a mixture.

A command that writes a whole folder (``dipc simulate --out``, ``dipc reproduce``, a study)
holds :func:`folder_lock` on it for the whole write: an exclusive ``flock`` on ``DIR/.dipc-lock``,
which records who holds it. A second writer is refused at once with a line naming the folder
and the holder; a single file written into a locked folder by another process is refused the
same way. The kernel drops the lock when its process ends, however it ends; the file itself is
removed on release.
"""

from __future__ import annotations

import contextlib
import datetime
import errno
import json
import os
import re
import secrets
import socket
import sys
import tempfile
import threading
from pathlib import Path

from ..errors import ConfigError, field_error

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None

LOCK_NAME = ".dipc-lock"
_PROBE = ".dipc-probe-"
_TEMP_RE = re.compile(r"^(\..+\.\d+-[0-9a-f]{8}\.tmp(\.[A-Za-z0-9]+)?|\.dipc-probe-.+)$")


class FolderBusy(ConfigError):
    """Another process is writing the folder."""


# ---------------------------------------------------------------------------- names and checks

def as_path(value, field: str = "path") -> Path:
    """``value`` as a Path; an empty name (which would mean the current folder) is refused."""
    if value is None or (isinstance(value, (str, bytes)) and not str(value).strip()):
        raise field_error(ConfigError, field, value if value is not None else None,
                          "a file or folder name, not empty (give '.' for the current folder)")
    if not isinstance(value, (str, os.PathLike)):
        raise field_error(ConfigError, field, value,
                          f"a file or folder name (a str or path, not {type(value).__name__})")
    return Path(value)


def temp_path(path, keep_suffix: bool = False) -> Path:
    """A hidden name next to ``path``, unique to this process and call."""
    path = Path(path)
    tail = path.suffix if keep_suffix else ""
    return path.with_name(f".{path.name}.{os.getpid()}-{secrets.token_hex(4)}.tmp{tail}")


def is_temp(path) -> bool:
    """True for a name made by :func:`temp_path` or the write test of :func:`check_folder`
    (a leftover of an interrupted write)."""
    return bool(_TEMP_RE.match(Path(path).name))


def check_folder(folder, field: str = "out") -> Path:
    """Refuse, before any work, a folder that is a file or cannot be created or written."""
    folder = as_path(folder, field)
    if folder.exists() and not folder.is_dir():
        raise field_error(ConfigError, field, str(folder), "a folder (a file of that name exists)")
    base = folder.absolute()   # the nearest folder above that exists
    while not base.exists() and base != base.parent:
        base = base.parent
    if not base.is_dir():
        raise field_error(ConfigError, field, str(folder),
                          f"a folder that can be created ({base} is a file)")
    try:  # the only reliable test (permissions, read-only mounts, root, ACLs): try it
        fd, probe = tempfile.mkstemp(prefix=_PROBE, dir=base)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise field_error(ConfigError, field, str(folder),
                          f"a folder you can write to ({base}: {exc.strerror or exc})") from None
    return folder


def check_file(path, overwrite: bool = False, field: str = "path") -> Path:
    """Refuse, before any work, an output file that exists (unless ``overwrite``), names a
    folder, or whose folder cannot be written or is being written by another process."""
    path = as_path(path, field)
    if path.is_dir():
        raise field_error(ConfigError, field, str(path), "a file name (it is a folder)")
    if path.exists() and not overwrite:
        raise field_error(ConfigError, field, str(path), "a file that does not exist yet (or pass "
                          "overwrite=True)")
    check_folder(path.parent, field)
    ensure_not_locked(path.parent, field)
    return path


# ---------------------------------------------------------------------------- atomic writes

@contextlib.contextmanager
def atomic_write(path, overwrite: bool = False, keep_suffix: bool = False, fsync: bool = False,
                 field: str = "path"):
    """``with atomic_write(p) as tmp: write(tmp)`` — ``p`` appears only when complete.

    Refuses an existing ``p`` unless ``overwrite`` (checked before and, race-free, after the
    write), and a folder another process holds with :func:`folder_lock`. ``keep_suffix`` keeps
    the extension on the temporary name (for writers that choose the format by it).
    """
    path = check_file(path, overwrite, field)
    refuse_links_below_lock(path.parent, field)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temp_path(path, keep_suffix)
    try:
        yield tmp
        if fsync:
            with open(tmp, "rb") as fh:
                os.fsync(fh.fileno())
        ensure_not_locked(path.parent, field)
        if overwrite:
            os.replace(tmp, path)
        else:
            try:
                os.link(tmp, path)  # fails if path exists, even when it appeared a moment ago
                appeared = False
            except FileExistsError:
                appeared = True
            except OSError:  # a file system without hard links: look at the name, then rename
                appeared = path.exists()
                if not appeared:
                    os.replace(tmp, path)
            if appeared:
                raise field_error(ConfigError, field, str(path),
                                  "a file that does not exist yet (or pass overwrite=True); it "
                                  "appeared while this one was being written")
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()   # (after a hard link: the temporary name)


def write_text(path, text: str, overwrite: bool = False, **kw) -> Path:
    """Write ``text`` (UTF-8) to ``path`` with :func:`atomic_write`."""
    with atomic_write(path, overwrite, **kw) as tmp:   # (it refuses an empty name first)
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def remove_temps(folder) -> None:
    """Remove leftovers of interrupted writes (names made by :func:`temp_path`) in ``folder``."""
    folder = Path(folder)
    if not folder.is_dir():
        return
    for p in folder.iterdir():
        if is_temp(p):
            with contextlib.suppress(OSError):
                p.unlink()


# ---------------------------------------------------------------------------- folder lock

_HELD: dict[str, FolderLock] = {}
_HELD_GUARD = threading.Lock()


def _key(folder: Path) -> str:
    return os.path.realpath(folder)


def _link_error(field: str, path: Path, what: str) -> ConfigError:
    target = os.readlink(path) if path.is_symlink() else "?"
    return field_error(ConfigError, field, str(path),
                       f"{what}, not a symbolic link (it points to {target!r}; dipc does not "
                       "write through links inside its output folders): remove the link")


def refuse_links_below_lock(folder, field: str = "path") -> None:
    """Refuse a symbolic link between a folder this process holds locked and ``folder`` (a
    study's ``parts/`` linked elsewhere would be written through)."""
    folder = Path(folder).absolute()
    chain = []
    for p in (folder, *folder.parents):
        if _key(p) in _HELD:
            for q in chain:
                if q.is_symlink():
                    raise _link_error(field, q, "a folder")
            return
        chain.append(p)


def _open_lock(lock_path: Path, flags: int, field: str) -> int:
    """Open the lock file without following a link (a link would be overwritten through)."""
    if lock_path.is_symlink():
        raise _link_error(field, lock_path, "dipc's lock file")
    try:
        return os.open(lock_path, flags | getattr(os, "O_NOFOLLOW", 0), 0o644)
    except OSError as exc:
        if exc.errno == errno.ELOOP:  # it became a link after the check
            raise _link_error(field, lock_path, "dipc's lock file") from None
        raise


def _holder_text(fd: int) -> str:
    """Who holds the lock whose file ``fd`` is open (what :meth:`FolderLock.acquire` wrote)."""
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        info = json.loads(os.read(fd, 4096).decode("utf-8"))
        return (f"process {info.get('pid')} on {info.get('host')}, "
                f"'{info.get('command')}', since {info.get('since')}")
    except (OSError, ValueError, AttributeError):
        return "another process"


def _busy(folder: Path, field: str, who: str) -> FolderBusy:
    return FolderBusy(f"{field} = {str(folder)!r}: is being written by {who}: wait until it has "
                      "finished, or choose another folder")


def _try_lock(fd: int, shared: bool = False) -> bool:
    if fcntl is None:  # pragma: no cover - Windows: msvcrt's lock is exclusive only
        import msvcrt

        try:
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
            if shared:
                msvcrt.locking(fd, msvcrt.LK_UNLCK, 1)
            return True
        except OSError:
            return False
    try:
        fcntl.flock(fd, (fcntl.LOCK_SH if shared else fcntl.LOCK_EX) | fcntl.LOCK_NB)
    except OSError as exc:
        if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            return False
        raise
    if shared:
        fcntl.flock(fd, fcntl.LOCK_UN)
    return True


class FolderLock:
    """An exclusive lock on an output folder (see the module docstring); re-entrant in the
    thread that holds it. Creates the folder if needed and removes it again on release if it
    is still empty."""

    def __init__(self, folder, what: str | None = None, field: str = "out"):
        self.folder = as_path(folder, field)
        self.field = field
        self.what = what or " ".join(os.path.basename(a) if i == 0 else a
                                     for i, a in enumerate(sys.argv)) or "python"
        self.fd: int | None = None
        self.created = False
        self.depth = 0
        self.thread = None
        self._owner: FolderLock | None = None

    @property
    def lock_path(self) -> Path:
        return self.folder / LOCK_NAME

    def acquire(self) -> FolderLock:
        with _HELD_GUARD:
            held = _HELD.get(_key(self.folder)) if self.folder.exists() else None
            if held is not None:
                if held.thread != threading.get_ident():
                    raise _busy(self.folder, self.field, "another thread of this process")
                held.depth += 1
                self._owner = held
                return held
        if self.folder.exists() and not self.folder.is_dir():
            raise field_error(ConfigError, self.field, str(self.folder),
                              "a folder (a file of that name exists)")
        try:
            if not self.folder.exists():
                self.folder.mkdir(parents=True)
                self.created = True
            while True:
                fd = _open_lock(self.lock_path, os.O_RDWR | os.O_CREAT, self.field)
                if not _try_lock(fd):
                    who = _holder_text(fd)
                    os.close(fd)
                    raise _busy(self.folder, self.field, who)
                try:  # the file we locked may have been removed by its last holder: retry
                    same = os.lstat(self.lock_path).st_ino == os.fstat(fd).st_ino
                except FileNotFoundError:
                    same = False
                if same:
                    break
                os.close(fd)
            info = {"pid": os.getpid(), "host": socket.gethostname(), "command": self.what,
                    "since": datetime.datetime.now().astimezone().isoformat(timespec="seconds")}
            os.ftruncate(fd, 0)
            os.lseek(fd, 0, os.SEEK_SET)
            os.write(fd, (json.dumps(info) + "\n").encode("utf-8"))
        except ConfigError:  # busy, or the lock is a link
            self._remove_if_created()
            raise
        except OSError as exc:
            self._remove_if_created()
            raise field_error(ConfigError, self.field, str(self.folder),
                              f"a folder you can write to ({exc.strerror or exc})") from None
        self.fd, self.depth, self.thread = fd, 1, threading.get_ident()
        self._owner = self
        with _HELD_GUARD:
            _HELD[_key(self.folder)] = self
        return self

    def release(self) -> None:
        if self.fd is None:
            return
        self.depth -= 1
        if self.depth > 0:
            return
        with _HELD_GUARD:
            _HELD.pop(_key(self.folder), None)
        with contextlib.suppress(OSError):  # while still holding it: nobody can be half-way in
            self.lock_path.unlink()
        os.close(self.fd)
        self.fd = None
        self._remove_if_created()

    def _remove_if_created(self) -> None:
        if self.created:
            with contextlib.suppress(OSError):
                self.folder.rmdir()  # only if nothing was written into it

    def __enter__(self) -> FolderLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        if self._owner is not None:
            self._owner.release()
            self._owner = None


#: ``with folder_lock(DIR):`` — hold ``DIR`` for this process (see :class:`FolderLock`)
folder_lock = FolderLock


def ensure_not_locked(folder, field: str = "path") -> None:
    """Refuse to write into ``folder`` while another process holds its lock."""
    folder = Path(folder)
    lock = folder / LOCK_NAME
    if _key(folder) in _HELD or not (lock.exists() or lock.is_symlink()):  # ours, or none
        return
    try:
        fd = _open_lock(lock, os.O_RDONLY, field)
    except OSError:
        return
    try:
        if not _try_lock(fd, shared=True):
            raise _busy(folder, field, _holder_text(fd))
    finally:
        os.close(fd)


def is_own_file(name: str) -> bool:
    """Names dipc itself puts in a folder besides its outputs (the lock, temporary files)."""
    return name == LOCK_NAME or is_temp(name)


__all__ = ["as_path", "atomic_write", "check_file", "check_folder", "ensure_not_locked",
           "folder_lock", "is_own_file", "is_temp", "remove_temps",
           "temp_path", "write_text", "FolderBusy", "FolderLock", "LOCK_NAME"]
