"""numba's thread count for one call (``threads=`` of the batch functions)."""

from __future__ import annotations

from ..errors import ConfigError, field_error


def check_threads(threads) -> None:
    if threads is None:
        return
    import numba

    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise field_error(ConfigError, "threads", threads,
                          f"an integer from 1 to {numba.config.NUMBA_NUM_THREADS}")


def call_threaded(threads, fn, *args, **kwargs):
    """``fn(*args, **kwargs)`` with numba's thread count capped at ``threads`` (None: as it is)."""
    if threads is None:
        return fn(*args, **kwargs)
    import numba

    check_threads(threads)
    old = numba.get_num_threads()
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    try:
        return fn(*args, **kwargs)
    finally:
        numba.set_num_threads(old)
