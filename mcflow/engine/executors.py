"""Executors: how independent tasks (chunks of frames) are run.

One small interface, ``map(fn, items) -> iterator of results in order``, which a distributed
engine plugs into (:mod:`mcflow.engine.dask_executor`).  ``fn`` and the items must be picklable
for :class:`ProcessExecutor` (top-level functions, plain data).
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time
from typing import Callable, Iterable, Iterator, Protocol


class Executor(Protocol):
    jobs: int
    shares_process: bool  # tasks run in this process (and share its one GL context)

    def map(self, fn: Callable, items: Iterable) -> Iterator: ...

    def close(self, cancel: bool = False) -> None: ...


class SerialExecutor:
    """Run tasks one after another in this process."""

    jobs = 1
    shares_process = True

    def map(self, fn, items):
        for item in items:
            yield fn(item)

    def close(self, cancel: bool = False) -> None:
        pass


class ThreadExecutor:
    """A local thread pool (for ops that release the GIL; GL ops still run serially)."""

    shares_process = True

    def __init__(self, jobs: int = 2):
        import concurrent.futures as cf

        self.jobs = max(1, jobs)
        self._pool = cf.ThreadPoolExecutor(self.jobs)

    def map(self, fn, items):
        return self._pool.map(fn, items)

    def close(self, cancel: bool = False) -> None:
        self._pool.shutdown(wait=not cancel, cancel_futures=cancel)


class ProcessExecutor:
    """A local process pool (spawned: each worker makes its own GL context).

    Workers live and die with this process: they ignore Ctrl-C (the parent decides), and each
    exits on its own within a second of the parent's death, even by ``kill -9`` (a parent-death
    signal where Linux offers one, and a watchdog thread everywhere), so nothing is left holding
    the caller's pipes.  ``close(cancel=True)`` stops them at once.
    """

    shares_process = False

    def __init__(self, jobs: int = 2):
        import concurrent.futures as cf
        import multiprocessing

        self.jobs = max(1, jobs)
        self._pool = cf.ProcessPoolExecutor(self.jobs, mp_context=multiprocessing.get_context("spawn"),
                                            initializer=_worker_start, initargs=(os.getpid(),))

    def map(self, fn, items):
        return self._pool.map(fn, items)

    def close(self, cancel: bool = False) -> None:
        if not cancel:
            self._pool.shutdown(cancel_futures=True)
            return
        procs = list((getattr(self._pool, "_processes", None) or {}).values())
        self._pool.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            with contextlib.suppress(Exception):
                proc.terminate()
        deadline = time.monotonic() + 1.0
        for proc in procs:
            with contextlib.suppress(Exception):
                proc.join(max(0.0, deadline - time.monotonic()))
                if proc.is_alive():
                    proc.kill()


def _worker_start(parent: int) -> None:
    """Runs first in every worker process: die with the parent, leave Ctrl-C to it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        with contextlib.suppress(Exception):
            import ctypes

            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)   # PR_SET_PDEATHSIG
    if os.getppid() != parent:   # the parent died before the death signal was armed
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), name="mcflow-parent-watch", daemon=True).start()


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(0.25)
    os._exit(1)


def make_executor(kind: str = "serial", jobs: int = 1, scheduler: str | None = None) -> Executor:
    """``serial`` | ``thread`` | ``process`` with ``jobs`` workers (1..256), or ``dask``: a local
    cluster of ``jobs`` worker processes, or the cluster whose scheduler is at ``scheduler``
    (see :mod:`mcflow.engine.dask_executor`)."""
    if not 1 <= jobs <= 256:
        raise ValueError(f"jobs must be 1..256, got {jobs}")
    if kind == "dask":
        from .dask_executor import DaskExecutor

        return DaskExecutor(jobs, scheduler)
    if scheduler:
        raise ValueError(f"a scheduler address is for --executor dask, not {kind}")
    if kind == "serial" or jobs <= 1 and kind != "process":
        return SerialExecutor()
    if kind == "thread":
        return ThreadExecutor(jobs)
    if kind == "process":
        return ProcessExecutor(jobs)
    raise ValueError(f"unknown executor {kind!r}; use serial, thread, process or dask")
