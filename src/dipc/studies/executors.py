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

import contextlib
import json
import math
import multiprocessing
import os
import signal
import sys
import threading
import time
import uuid
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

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


def _check_count(name: str, value, what: str) -> None:
    if value is not None and (isinstance(value, bool) or not isinstance(value, int)
                              or not 1 <= value <= MAX_PROCESSES):
        raise ConfigError(f"{name} = {value!r}: must be an integer in [1, {MAX_PROCESSES}] "
                          f"({what})")


def _with_threads(task, threads):
    if isinstance(task, dict) and "threads" in task and task.get("threads") is None:
        task = dict(task, threads=threads)
    return task


#: exit status of a worker process that found itself importing an unguarded script (below)
EXIT_UNGUARDED_MAIN = 86

UNGUARDED_MAIN = (
    "run_study was called while a local worker process was starting: the script that calls it "
    "has no `if __name__ == \"__main__\":` guard, and every worker imports the script again "
    "(spawn); put the call under `if __name__ == \"__main__\":` (or pass "
    "executor=InlineExecutor())")


def refuse_in_spawn_bootstrap() -> None:
    """Called at the start of a study: in a worker that is importing an unguarded script (a
    spawned process still importing the parent's main script), end the worker at once (no
    traceback, no study started); the parent sees the exit status and says what to add
    (:data:`UNGUARDED_MAIN`)."""
    if getattr(multiprocessing.current_process(), "_inheriting", False):
        os._exit(EXIT_UNGUARDED_MAIN)


#: the most local worker processes, and numba threads per chunk, a study may ask for (far more
#: than any machine's cores; a typo of a huge number would start that many processes)
MAX_PROCESSES = 1024


def _worker_init(threads: int) -> None:
    # Ctrl-C goes to the whole process group: the parent handles it and stops the workers,
    # which must not print a traceback of their own
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # end this worker as soon as the process that started it is gone (killed with SIGKILL,
    # ended by SIGTERM, crashed): a pool must not outlive its client
    parent = multiprocessing.parent_process()

    def watch():
        parent.join()   # waits on the parent's sentinel: returns when the parent has exited
        os._exit(1)

    if parent is not None:  # (None: not a multiprocessing child)
        threading.Thread(target=watch, name="dipc-watch-parent", daemon=True).start()
    with contextlib.suppress(Exception):  # numba missing or refusing: the default is fine
        import numba

        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))


class LocalExecutor(Executor):
    """Chunks in ``workers`` local processes (default: one per core)."""

    name = "local"

    def __init__(self, workers: int | None = None, threads: int = 1, max_attempts: int = 3):
        _check_count("workers", workers, "local processes")
        self.workers = workers or os.cpu_count() or 1
        self.threads = threads
        self.max_attempts = max_attempts
        self._pool = None
        self._procs: list = []   # the worker processes of the current pool

    def describe(self) -> str:
        return f"local, {self.workers} process{'es' if self.workers > 1 else ''}"

    def run(self, fn, tasks, on_result):
        pending = dict(tasks)
        attempts = dict.fromkeys(pending, 0)
        while pending:
            if self._pool is None:
                refuse_in_spawn_bootstrap()
                self._procs = []
                self._pool = ProcessPoolExecutor(max_workers=self.workers,
                                                 mp_context=multiprocessing.get_context("spawn"),
                                                 initializer=_worker_init, initargs=(self.threads,))
            futs = {}
            for key, task in pending.items():
                attempts[key] += 1
                futs[self._pool.submit(fn, _with_threads(task, self.threads))] = key
            self._procs = list(getattr(self._pool, "_processes", {}).values()) or self._procs
            broken = False
            try:   # (a broken pool fails every unfinished future: each one is then done)
                waiting = set(futs)
                while waiting:
                    # a timed wait: Ctrl-C sent to the process group may be taken by one of the
                    # pool's threads, and then only returning to the interpreter runs Python's
                    # handler; a main thread blocked in an untimed wait never does (the client
                    # hung after Ctrl-C, its main thread in futex_wait: stack in the tests)
                    done, waiting = wait(waiting, timeout=0.2, return_when=FIRST_COMPLETED)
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
            except BaseException:
                self.terminate()
                raise
            if broken:   # every chunk that finished is kept: start a fresh pool for the rest
                unguarded = self._unguarded_main()
                self.terminate()
                if unguarded:
                    raise ConfigError(UNGUARDED_MAIN)
                over = [k for k in pending if attempts[k] >= self.max_attempts]
                if over:
                    raise SimulationError(
                        f"chunk {over[0]!r}: a worker process died {attempts[over[0]]} times "
                        "running it (out of memory? killed?); the finished chunks are kept, "
                        "run the study again to retry")

    def _unguarded_main(self) -> bool:
        """Did a worker end because it was importing a script without a main guard? A dead
        worker's exit code is known only once it is reaped: each is joined briefly first (on a
        loaded machine the pool can break before that, and the code read None: the study then
        retried the chunk until it reported a worker dying three times instead)."""
        deadline = time.monotonic() + 2.0
        for p in self._procs:
            if getattr(p, "exitcode", 0) is None:
                with contextlib.suppress(Exception):
                    p.join(timeout=max(0.0, deadline - time.monotonic()))
        return any(getattr(p, "exitcode", None) == EXIT_UNGUARDED_MAIN for p in self._procs)

    def terminate(self) -> None:
        """Stop the worker processes now (they were started by this executor)."""
        pool, self._pool = self._pool, None
        if pool is None:
            return
        procs = list(getattr(pool, "_processes", {}).values())
        for p in procs:
            with contextlib.suppress(Exception):
                p.terminate()
        with contextlib.suppress(Exception):
            pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            with contextlib.suppress(Exception):
                p.join(timeout=5)
                if p.is_alive():   # SIGTERM not acted on in 5 s (a loaded machine): SIGKILL
                    p.kill()
                    p.join(timeout=5)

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
                 client=None, threads: int = 1, retries: int = 2, timeout: float = 20.0,
                 quiet: bool = False):
        try:
            from distributed import Client
        except ModuleNotFoundError:
            raise ConfigError("--scheduler needs Dask: pip install 'dipc[studies]'") from None
        self.threads = threads
        self.retries = retries
        self._own = client is None
        if client is None:
            timeout = check_timeout(timeout)
            if scheduler_file is not None:
                address = read_scheduler_file(scheduler_file)
            elif not isinstance(address, str) or "://" not in address:
                raise ConfigError(f"scheduler = {address!r}: must be an address like "
                                  "tcp://HOST:PORT")
            try:
                client = Client(address, timeout=timeout)
            except (OSError, TimeoutError, ValueError, AssertionError, KeyError,
                    TypeError) as exc:
                raise ConfigError(f"scheduler = {address!r}: must be a reachable Dask scheduler "
                                  f"({type(exc).__name__}: {exc})") from None
        self.client = client
        # what describe() says, kept so that it can still be said after close()
        self.address = getattr(getattr(client, "scheduler", None), "address", None) or "?"
        self.workers = self._count_workers()
        if self.workers == 0 and self._own:
            self._wait_for_workers(timeout, quiet)

    def _count_workers(self) -> int:
        try:
            return len(self.client.scheduler_info().get("workers", {}))
        except Exception:  # pragma: no cover
            return 1

    def _wait_for_workers(self, timeout: float, quiet: bool) -> None:
        """A scheduler without workers would take the chunks and never run them: say so, wait
        up to ``timeout`` seconds for a first worker, then give up with one line."""
        if not quiet:
            print(f"waiting up to {timeout:g} s for a Dask worker to join {self.address} "
                  "(the scheduler has none) …", file=sys.stderr, flush=True)
        try:
            self.client.wait_for_workers(1, timeout=timeout)
        except (TimeoutError, OSError):
            self.close()
            raise ConfigError(
                f"scheduler = {self.address!r}: must have at least one worker; none joined in "
                f"{timeout:g} s (start one with: dask worker {self.address}; or raise "
                f"--connect-timeout)") from None
        self.workers = max(1, self._count_workers())

    def describe(self) -> str:
        return f"dask {self.address}, {self.workers} worker(s)"

    def run(self, fn, tasks, on_result):
        from distributed import as_completed

        token = uuid.uuid4().hex[:8]
        futs = {self.client.submit(fn, _with_threads(task, self.threads), pure=False,
                                   retries=self.retries, key=f"dipc-study-{token}-{key}"): key
                for key, task in tasks.items()}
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
                with contextlib.suppress(Exception):
                    f.cancel()
            raise

    def close(self) -> None:
        if self._own and self.client is not None:
            with contextlib.suppress(Exception):
                self.client.close()
        self.client = None if self._own else self.client


def check_timeout(timeout) -> float:
    """The time to wait for a Dask scheduler (and its first worker): finite seconds > 0."""
    if (isinstance(timeout, bool) or not isinstance(timeout, (int, float))
            or not math.isfinite(timeout) or timeout <= 0):
        raise ConfigError(f"connect_timeout = {timeout!r}: must be a finite number of seconds "
                          "> 0 (the wait for the Dask scheduler and its first worker)")
    return float(timeout)


def read_scheduler_file(path) -> str:
    """The scheduler address in a Dask scheduler file (JSON with an "address")."""
    what = "an existing Dask scheduler file (JSON with the scheduler's \"address\")"
    if not os.path.isfile(path):
        raise ConfigError(f"scheduler_file = {str(path)!r}: must be {what}")
    try:
        with open(path, encoding="utf-8") as fh:
            cfg = json.load(fh)
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ConfigError(f"scheduler_file = {str(path)!r}: must be {what} "
                          f"({type(exc).__name__}: {exc})") from None
    address = cfg.get("address") if isinstance(cfg, dict) else None
    if not isinstance(address, str) or "://" not in address:
        raise ConfigError(f"scheduler_file = {str(path)!r}: must be {what}; its address is "
                          f"{address!r}")
    return address


def make_executor(scheduler: str | None = None, scheduler_file: str | None = None,
                  workers: int | None = None, threads: int | None = None,
                  inline: bool = False, timeout: float = 20.0, quiet: bool = False) -> Executor:
    """The executor the command line asks for (local processes unless a scheduler is named)."""
    check_timeout(timeout)
    _check_count("threads", threads, "numba threads per chunk")
    if scheduler and scheduler_file:
        raise ConfigError(f"scheduler = {scheduler!r}: must not be given with a scheduler file")
    if scheduler or scheduler_file:
        return DaskExecutor(scheduler, scheduler_file, threads=threads or 1, timeout=timeout,
                            quiet=quiet)
    if inline:
        return InlineExecutor(threads)
    return LocalExecutor(workers, threads=threads or 1)
