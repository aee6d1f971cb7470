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


def spread(fn, rows: int, *args) -> None:
    """``fn(first, last, *args)`` over chunks of ``range(rows)`` on numba's thread count of Python
    threads (``fn`` compiled with ``nogil=True``, so the chunks run on all cores at once).

    Chunks are taken in turn as threads come free (about 16 per thread: a run caught early and
    one that lasts its whole duration even out). Each row is one independent run, so the result
    is the same for any thread count or chunking. Ctrl-C cancels the chunks not yet started."""
    import numba

    threads = min(numba.get_num_threads(), rows)
    if threads <= 1:
        fn(0, rows, *args)
        return
    from concurrent.futures import ThreadPoolExecutor

    size = -(-rows // (16 * threads))
    pool = ThreadPoolExecutor(max_workers=threads, thread_name_prefix="dipc-batch")
    try:
        for job in [pool.submit(fn, i, min(i + size, rows), *args) for i in range(0, rows, size)]:
            job.result()
    finally:
        pool.shutdown(wait=False, cancel_futures=True)
