"""Where the chunks of a study run: local worker processes (default), a Dask cluster, or inline.

Every executor has one method, ``run(fn, tasks, on_result)``: it runs ``fn(task)`` for each
``key -> task`` of ``tasks`` and calls ``on_result(key, result)`` in the calling thread as each
chunk finishes (in any order). The caller writes each result to disk at once, so whatever
happens later (Ctrl-C, a killed worker, a killed client) the finished chunks are kept.

* :class:`LocalExecutor` — ``concurrent.futures.ProcessPoolExecutor`` with spawned workers
  (numba's thread pools are not fork-safe), one numba thread each by default. A worker that dies
  breaks the pool: the pool is rebuilt and the unfinished chunks run again (up to
  ``max_attempts`` times each).
* :class:`DaskExecutor` — a ``distributed.Client`` on ``tcp://HOST:PORT`` or a scheduler file;
  the scheduler itself reruns a chunk whose worker died (``retries`` more for errors).
* :class:`InlineExecutor` — in the calling process, one chunk after another (tests, debugging).
"""

from __future__ import annotations

import os
import signal
import uuid
from collections.abc import Callable

from ..errors import ConfigError, DipcError, SimulationError


class Executor:
    name = "executor"
    workers = 1

    def run(self, fn: Callable, tasks: dict, on_result: Callable) -> None:  # pragma: no cover
        raise NotImplementedError

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def describe(self) -> str:
        return self.name


class InlineExecutor(Executor):
    """Run each chunk in this process (numba's threads still use every core)."""

    name = "inline"

    def __init__(self, threads: int | None = None):
        self.threads = threads

    def run(self, fn, tasks, on_result):
        for key, task in tasks.items():
            on_result(key, fn(_with_threads(task, self.threads)))


def _with_threads(task, threads):
    if isinstance(task, dict) and "threads" in task and task.get("threads") is None:
        task = dict(task, threads=threads)
    return task


def _worker_init(threads: int) -> None:
    # Ctrl-C goes to the whole process group: the parent handles it and stops the workers,
    # which must not print a traceback of their own
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        import numba

        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    except Exception:  # pragma: no cover - numba missing or refusing: the default is fine
        pass


class LocalExecutor(Executor):
    """Chunks in ``workers`` local processes (default: one per core)."""

    name = "local"

    def __init__(self, workers: int | None = None, threads: int = 1, max_attempts: int = 3):
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                    or workers < 1):
            raise ConfigError(f"workers = {workers!r}: must be an integer ≥ 1")
        self.workers = workers or os.cpu_count() or 1
        self.threads = threads
        self.max_attempts = max_attempts
        self._pool = None

    def describe(self) -> str:
        return f"local, {self.workers} process{'es' if self.workers > 1 else ''}"

    def _new_pool(self):
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        ctx = multiprocessing.get_context("spawn")
        return ProcessPoolExecutor(max_workers=self.workers, mp_context=ctx,
                                   initializer=_worker_init, initargs=(self.threads,))

    def run(self, fn, tasks, on_result):
        from concurrent.futures import FIRST_COMPLETED, wait
        from concurrent.futures.process import BrokenProcessPool

        pending = dict(tasks)
        attempts = dict.fromkeys(pending, 0)
        while pending:
            if self._pool is None:
                self._pool = self._new_pool()
            futs = {}
            for key, task in pending.items():
                attempts[key] += 1
                futs[self._pool.submit(fn, _with_threads(task, self.threads))] = key
            broken = False
            try:
                waiting = set(futs)
                while waiting:
                    done, waiting = wait(waiting, return_when=FIRST_COMPLETED)
                    for f in done:
                        key = futs[f]
                        exc = f.exception()
                        if exc is None:
                            on_result(key, f.result())
                            pending.pop(key, None)
                        elif isinstance(exc, BrokenProcessPool):
                            broken = True
                        elif isinstance(exc, DipcError):
                            raise exc
                        else:
                            raise SimulationError(
                                f"chunk {key!r} failed in a worker process "
                                f"({type(exc).__name__}: {exc}); the finished chunks are "
                                "kept") from exc
                    if broken:
                        break
            except BaseException:
                self.terminate()
                raise
            if broken:
                # collect what did finish before the pool broke, then start a fresh pool
                for f, key in futs.items():
                    if key in pending and f.done() and not f.cancelled() and f.exception() is None:
                        on_result(key, f.result())
                        pending.pop(key, None)
                self.terminate()
                over = [k for k in pending if attempts[k] >= self.max_attempts]
                if over:
                    raise SimulationError(
                        f"chunk {over[0]!r}: a worker process died {attempts[over[0]]} times "
                        "running it (out of memory? killed?); the finished chunks are kept, "
                        "run the study again to retry")

    def terminate(self) -> None:
        """Stop the worker processes now (they were started by this executor)."""
        pool, self._pool = self._pool, None
        if pool is None:
            return
        procs = list(getattr(pool, "_processes", {}).values())
        for p in procs:
            try:
                p.terminate()
            except Exception:
                pass
        try:
            pool.shutdown(wait=False, cancel_futures=True)
        except Exception:
            pass
        for p in procs:
            try:
                p.join(timeout=5)
            except Exception:
                pass

    def close(self) -> None:
        pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)


class DaskExecutor(Executor):
    """Chunks on a Dask distributed cluster.

    Give ``address`` (``tcp://HOST:PORT``), ``scheduler_file``, or an existing ``client``. The
    workers need ``dipc`` installed (the same version). ``threads`` is numba's thread count per
    chunk (1 suits one Dask thread per core).
    """

    name = "dask"

    def __init__(self, address: str | None = None, scheduler_file: str | None = None,
                 client=None, threads: int = 1, retries: int = 2, timeout: float = 20.0):
        try:
            from distributed import Client
        except ModuleNotFoundError:
            raise ConfigError("--scheduler needs Dask: pip install 'dipc[studies]'") from None
        self.threads = threads
        self.retries = retries
        self._own = client is None
        if client is None:
            try:
                if scheduler_file is not None:
                    if not os.path.isfile(scheduler_file):
                        raise ConfigError(f"scheduler_file = {scheduler_file!r}: must be an "
                                          "existing Dask scheduler file")
                    client = Client(scheduler_file=scheduler_file, timeout=timeout)
                else:
                    if not isinstance(address, str) or "://" not in address:
                        raise ConfigError(f"scheduler = {address!r}: must be an address like "
                                          "tcp://HOST:PORT")
                    client = Client(address, timeout=timeout)
            except DipcError:
                raise
            except (OSError, TimeoutError, ValueError) as exc:
                where = scheduler_file if scheduler_file is not None else address
                raise ConfigError(f"scheduler = {where!r}: must be a reachable Dask scheduler "
                                  f"({type(exc).__name__}: {exc})") from None
        self.client = client
        try:
            self.workers = max(1, len(client.scheduler_info().get("workers", {})))
        except Exception:  # pragma: no cover
            self.workers = 1

    def describe(self) -> str:
        return f"dask {self.client.scheduler.address}, {self.workers} worker(s)"

    def run(self, fn, tasks, on_result):
        from distributed import as_completed

        token = uuid.uuid4().hex[:8]
        futs = {}
        for key, task in tasks.items():
            f = self.client.submit(fn, _with_threads(task, self.threads), pure=False,
                                   retries=self.retries, key=f"dipc-study-{token}-{key}")
            futs[f] = key
        try:
            for f in as_completed(list(futs)):
                key = futs[f]
                try:
                    res = f.result()
                except DipcError:
                    raise
                except Exception as exc:
                    raise SimulationError(
                        f"chunk {key!r} failed on the cluster ({type(exc).__name__}: {exc}); "
                        "the finished chunks are kept, run the study again to retry") from None
                on_result(key, res)
                f.release()
        except BaseException:
            for f in futs:
                try:
                    f.cancel()
                except Exception:
                    pass
            raise

    def close(self) -> None:
        if self._own and self.client is not None:
            try:
                self.client.close()
            except Exception:
                pass
        self.client = None if self._own else self.client


def make_executor(scheduler: str | None = None, scheduler_file: str | None = None,
                  workers: int | None = None, threads: int | None = None,
                  inline: bool = False, timeout: float = 20.0) -> Executor:
    """The executor the command line asks for (local processes unless a scheduler is named)."""
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                or threads < 1):
        raise ConfigError(f"threads = {threads!r}: must be an integer ≥ 1")
    if scheduler and scheduler_file:
        raise ConfigError(f"scheduler = {scheduler!r}: must not be given with a scheduler file")
    if scheduler or scheduler_file:
        return DaskExecutor(scheduler, scheduler_file, threads=threads or 1, timeout=timeout)
    if inline:
        return InlineExecutor(threads)
    return LocalExecutor(workers, threads=threads or 1)
