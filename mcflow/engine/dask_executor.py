"""The Dask executor: the engine's chunks of frames run on a dask.distributed cluster.

``DaskExecutor(jobs)`` starts a ``LocalCluster`` of ``jobs`` single-threaded worker processes on
this machine; ``DaskExecutor(scheduler="tcp://HOST:PORT")`` (or ``$MCFLOW_DASK_SCHEDULER``) uses a
cluster that runs already.  It is the engine's one executor interface, ``map(fn, items)``:

- a task is a :class:`~mcflow.engine.worker.FrameTask`: a store root, an op and data hashes.  The
  worker reads its inputs from the store and writes its frames to it, and the task returns
  ``(t, digest, size)`` per frame, so no array ever travels through the scheduler.  The store
  must be one every worker reaches: a shared folder at the same path, or an fsspec URL.
- results come back in the order of ``items``; the caller's progress bar moves as they arrive.
- a worker killed mid-task (out of memory, a node lost) has its task run again elsewhere: Dask's
  ``allowed-failures`` counts those.  A task that raises is not retried (``retries=0``): the same
  inputs would raise the same error, which fails the run once, naming the node and frame.
- each worker process makes its own GL context on first use; :class:`McflowWorker` sets
  ``MCFLOW_WORKER_INDEX`` in it, by which the renderer gives worker ``i`` the EGL device ``i mod n``
  of the ``n`` GPUs it sees (see ``mcflow.render.egl_devices``).

Nothing here is part of a key: the same graph on Dask, on the process pool or serially stores
the same blobs under the same keys.
"""

from __future__ import annotations

import logging
import os
import sys
import uuid

SCHEDULER_ENV = "MCFLOW_DASK_SCHEDULER"
WORKER_INDEX_ENV = "MCFLOW_WORKER_INDEX"


try:
    import distributed
except ImportError:   # pragma: no cover - a dependency of mcflow
    raise ValueError("--executor dask needs dask.distributed: pip install 'dask[distributed]'") from None


class McflowWorker(distributed.WorkerPlugin):
    """A Dask worker plugin: tells the worker process its index, before any GL context is made."""

    name = "mcflow-worker"
    idempotent = True

    def setup(self, worker) -> None:
        try:
            index = int(str(worker.name).rsplit("-", 1)[-1])   # a LocalCluster names workers 0, 1, ...
        except ValueError:
            index = sum(str(worker.address).encode())   # stable per worker address
        os.environ[WORKER_INDEX_ENV] = str(index)   # the renderer picks its GPU by it (MCFLOW_EGL_DEVICE)


class DaskExecutor:
    """Tasks on a dask.distributed cluster (see the module's docstring)."""

    shares_process = False

    def __init__(self, jobs: int = 2, scheduler: str | None = None, *, say=None):
        say = say or (lambda m: print(f"mcflow: {m}", file=sys.stderr, flush=True))
        address = scheduler or os.environ.get(SCHEDULER_ENV) or None
        self.cluster = None
        if address:
            try:
                self.client = distributed.Client(address, timeout="20s")
            except (OSError, TimeoutError, ValueError) as e:
                raise ValueError(f"could not reach the Dask scheduler at {address}: {e}") from None
        else:
            self.cluster = distributed.LocalCluster(
                n_workers=max(1, jobs), threads_per_worker=1, processes=True, dashboard_address=":0",
                silence_logs=logging.ERROR, worker_dashboard_address=None)
            self.client = distributed.Client(self.cluster)
        try:
            self.client.register_plugin(McflowWorker(), name=McflowWorker.name)
            workers = self.client.scheduler_info().get("workers", {})
        except BaseException:
            self.close(cancel=True)
            raise
        self.jobs = max(1, sum(w.get("nthreads", 1) for w in workers.values()))
        where = f"cluster at {address}" if address else "local cluster"
        link = self.dashboard()
        say(f"dask {where}: {len(workers)} workers, {self.jobs} threads; "
            + (f"dashboard {link}" if link else "no dashboard (pip install bokeh for one)"))

    def check_store(self, root: str) -> None:
        """Refuse a cache some worker cannot read: the tasks would find none of their inputs."""
        try:
            seen = self.client.run(_sees_cache, root)
        except Exception as e:   # mcflow missing on a worker, a worker that cannot run it
            raise ValueError(f"the Dask workers cannot open the cache {root}: {type(e).__name__}: {e}") from None
        blind = sorted(w for w, ok in seen.items() if not ok)
        if blind:
            raise ValueError(f"the cache {root} is not visible from {len(blind)} of {len(seen)} Dask workers "
                             f"(e.g. {blind[0]}): put it where every worker reaches it, a shared folder at the "
                             f"same path or an fsspec URL (--cache s3://BUCKET/PATH)")

    def dashboard(self) -> str | None:
        """The dashboard's address, where the scheduler serves one."""
        try:
            services = self.client.scheduler_info().get("services", {})
        except Exception:
            return None
        return self.client.dashboard_link if "dashboard" in services else None

    def map(self, fn, items):
        items = list(items)
        run = uuid.uuid4().hex[:12]   # task names: this map's, never a key of the cache
        futures = self.client.map(fn, items, key=[f"mcflow-{getattr(fn, '__name__', 'task')}-{run}-{i}"
                                                  for i in range(len(items))], pure=False, retries=0)
        try:
            for item, future in zip(items, futures):
                try:
                    yield future.result()
                except distributed.KilledWorker as e:
                    raise ValueError(f"{_what(item)}: the workers running it died each time it ran ({e}); "
                                     f"it may need more memory than a worker has") from None
        finally:
            self.client.cancel([f for f in futures if not f.done()])

    def submit(self, fn, item):
        """Start one task (a whole-clip node); a future whose ``result()`` is its return value."""
        name = getattr(item, "node", None) or getattr(fn, "__name__", "task")
        return self.client.submit(fn, item, key=f"mcflow-{name}-{uuid.uuid4().hex[:12]}", pure=False, retries=0)

    def first_done(self, futures: list) -> list:
        """Wait until one of ``futures`` is done; those that are."""
        done, _ = distributed.wait(futures, return_when="FIRST_COMPLETED")
        return [f for f in futures if f in done]

    def cancel(self, futures: list) -> None:
        """Stop tasks no longer wanted (a run that failed or was interrupted)."""
        try:
            self.client.cancel(futures)
        except Exception:   # a client already closing
            pass

    def close(self, cancel: bool = False) -> None:
        for thing in (getattr(self, "client", None), self.cluster):
            if thing is not None:
                try:
                    thing.close(timeout=2 if cancel else 20)
                except Exception:   # a cluster already gone, a closing loop
                    pass


def _what(item) -> str:
    frames = [f[0] for f in getattr(item, "frames", ())]
    if not frames:
        return "a task"
    return f"frame {frames[0]}" if len(frames) == 1 else f"frames {frames[0]}-{frames[-1]}"


def _sees_cache(root: str) -> bool:
    """In a worker: whether the cache at ``root`` is there (its marker written by the run that uses it)."""
    from .store import Store

    return Store(root).is_cache()
