"""The compiler switch: numba's ``njit`` when it is importable, the identity otherwise.

Every equation of the package is written once, as scalar Python on floats, and decorated with
:func:`njit` here. With numba installed (a core dependency) the same source is compiled and
cached; with ``NUMBA_DISABLE_JIT=1`` (numba's own switch) or without numba it runs as plain
Python, which is how the benchmarks measure the speed-up and how tests compare the two paths.
"""

from __future__ import annotations

try:  # pragma: no cover - exercised by the environment, not by a test
    import numba as _numba

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover
    _numba = None
    HAVE_NUMBA = False


def njit(fn=None, **kwargs):
    """``numba.njit(cache=True)`` or, without numba, return the function unchanged."""
    opts = {"cache": True, "nogil": True}
    opts.update(kwargs)

    def wrap(f):
        if _numba is None:
            return f
        return _numba.njit(**opts)(f)

    return wrap(fn) if fn is not None else wrap


if _numba is not None:
    prange = _numba.prange

    def jit_disabled() -> bool:
        """True when numba runs everything as plain Python (``NUMBA_DISABLE_JIT=1``)."""
        return bool(_numba.config.DISABLE_JIT)
else:  # pragma: no cover
    prange = range

    def jit_disabled() -> bool:
        return True
