"""The compiler switch: numba's ``njit`` when it is importable, the identity otherwise.

Every equation of the package is written once, as scalar Python on floats, and decorated with
:func:`njit` here. With numba installed (a core dependency) the same source is compiled and
cached; with ``NUMBA_DISABLE_JIT=1`` (numba's own switch) or without numba it runs as plain
Python, which is how the benchmarks measure the speed-up and how tests compare the two paths.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
from pathlib import Path

#: the package's folder (this file sits in its ``_util/``): the files the fingerprint covers
PACKAGE = Path(__file__).resolve().parent.parent

try:  # pragma: no cover - exercised by the environment, not by a test
    import numba as _numba
except ImportError:  # pragma: no cover
    _numba = None
HAVE_NUMBA = _numba is not None


def kernel_modules(folder) -> list:
    """Every Python file of the package, recursively (sorted): the modules whose compiled code
    numba may cache. numba checks a cached function against its own file only, not against the
    functions it calls in other files, so an edit of ``_physics.py`` would leave a stale loop in
    the cache (0.1 listed the kernel modules by hand and missed ``studies/``: its ROA loop kept
    the old dynamics). We fingerprint them all and drop the package's cache files when the
    fingerprint changes."""
    return sorted(p for p in folder.rglob("*.py") if "__pycache__" not in p.parts)


def _fingerprint(folder) -> str:
    h = hashlib.sha256()
    for path in kernel_modules(folder):
        h.update(path.relative_to(folder).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _cache_files(here):
    """numba's cache files of this package: beside the sources, or under NUMBA_CACHE_DIR."""
    root = os.environ.get("NUMBA_CACHE_DIR")
    base = Path(root) if root else here
    # beside the sources: every __pycache__ of the package, its subpackages' too (a stale
    # controller kernel in controllers/__pycache__ kept an old configuration layout)
    keep = (lambda d: "dipc" in str(d)) if root else (lambda d: d.name == "__pycache__")
    files = [f for pat in ("*.nbi", "*.nbc") for f in base.rglob(pat) if keep(f.parent)]
    return (base if root else here / "__pycache__"), files


def _refresh_cache() -> None:
    """Delete numba's cache files of this package when any kernel module changed."""
    with contextlib.suppress(OSError):  # a read-only install: nothing to refresh here
        want = _fingerprint(PACKAGE)
        cache, files = _cache_files(PACKAGE)
        stamp = cache / "dipc-kernels.sha256"
        if stamp.is_file() and stamp.read_text().strip() == want:
            return
        for f in files:
            with contextlib.suppress(OSError):
                f.unlink()
        cache.mkdir(parents=True, exist_ok=True)
        tmp = cache / f"dipc-kernels.{os.getpid()}.tmp"
        tmp.write_text(want + "\n")
        tmp.replace(stamp)


if _numba is not None:
    _refresh_cache()


def njit(fn=None, **kwargs):
    """``numba.njit(cache=True)`` or, without numba, return the function unchanged."""
    opts = {"cache": True, "nogil": True, **kwargs}

    def wrap(f):
        return f if _numba is None else _numba.njit(**opts)(f)

    return wrap(fn) if fn is not None else wrap


prange = range if _numba is None else _numba.prange


def jit_disabled() -> bool:
    """True when everything runs as plain Python (``NUMBA_DISABLE_JIT=1``, or no numba)."""
    return _numba is None or bool(_numba.config.DISABLE_JIT)
