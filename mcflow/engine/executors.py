"""Executors: how independent tasks (chunks of frames) are run.

One small interface, ``map(fn, items) -> iterator of results in order``, so a
distributed engine can plug in later.  ``fn`` and the items must be picklable
for :class:`ProcessExecutor` (top-level functions, plain data).
"""

from __future__ import annotations

from typing import Callable, Iterable, Iterator, Protocol


class Executor(Protocol):
    jobs: int
    shares_process: bool  # tasks run in this process (and share its one GL context)

    def map(self, fn: Callable, items: Iterable) -> Iterator: ...

    def close(self) -> None: ...


class SerialExecutor:
    """Run tasks one after another in this process."""

    jobs = 1
    shares_process = True

    def map(self, fn, items):
        for item in items:
            yield fn(item)

    def close(self) -> None:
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

    def close(self) -> None:
        self._pool.shutdown()


class ProcessExecutor:
    """A local process pool (spawned: each worker makes its own GL context)."""

    shares_process = False

    def __init__(self, jobs: int = 2):
        import concurrent.futures as cf
        import multiprocessing

        self.jobs = max(1, jobs)
        self._pool = cf.ProcessPoolExecutor(self.jobs, mp_context=multiprocessing.get_context("spawn"))

    def map(self, fn, items):
        return self._pool.map(fn, items)

    def close(self) -> None:
        self._pool.shutdown(cancel_futures=True)


def make_executor(kind: str = "serial", jobs: int = 1) -> Executor:
    """``serial`` | ``thread`` | ``process`` with ``jobs`` workers."""
    if kind == "serial" or jobs <= 1 and kind != "process":
        return SerialExecutor()
    if kind == "thread":
        return ThreadExecutor(jobs)
    if kind == "process":
        return ProcessExecutor(jobs)
    raise ValueError(f"unknown executor {kind!r}; use serial, thread or process")
