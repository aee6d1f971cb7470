"""dipc._util.threads.spread: a batch's rows in chunks over threads, each row exactly once."""

from __future__ import annotations

import threading

import numba
import numpy as np
import pytest

from dipc._util.threads import call_threaded, spread


def _marker(first, last, hits, who):
    """Counts each row it is given and notes the thread that ran it."""
    for i in range(first, last):
        hits[i] += 1
        who[i] = threading.get_ident()


@pytest.mark.parametrize("rows", [0, 1, 2, 3, 31, 32, 33, 1000])
@pytest.mark.parametrize("threads", [1, 2])
def test_every_row_runs_exactly_once_whatever_the_thread_count(rows, threads):
    threads = min(threads, numba.config.NUMBA_NUM_THREADS)
    hits, who = np.zeros(rows, dtype=int), np.zeros(rows, dtype=np.int64)
    call_threaded(threads, spread, _marker, rows, hits, who)
    np.testing.assert_array_equal(hits, np.ones(rows, dtype=int))
    if threads == 1:   # one thread: the caller's own, no pool
        assert set(who.tolist()) <= {threading.get_ident()}


def test_a_failing_chunk_raises_in_the_caller():
    def boom(first, last):
        if first <= 50 < last:
            raise ValueError("row 50")

    with pytest.raises(ValueError, match="row 50"):
        call_threaded(min(2, numba.config.NUMBA_NUM_THREADS), spread, boom, 100)


def test_two_threads_run_two_chunks_at_the_same_time():
    """Each pool thread's first chunk waits for the other's: a spread that ran its chunks one
    after another (or on one thread) would break the barrier instead of meeting there."""
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("numba has one thread here")
    barrier, seen = threading.Barrier(2, timeout=30), threading.local()

    def meet(first, last):
        if not getattr(seen, "met", False):
            seen.met = True
            barrier.wait()

    call_threaded(2, spread, meet, 100)
