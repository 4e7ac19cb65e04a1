"""Work that may run in another process: loading values, computing frames.

Everything here takes plain, picklable data (a store root, op name, data
hashes) so the same code serves the serial, thread and process executors.
"""

from __future__ import annotations

import importlib
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any, Iterator

from .codec import decode
from .frames import encode_frame, set_active_store
from ..op import REGISTRY
from .store import Store

_CACHE: "OrderedDict[tuple[str, str], Any]" = OrderedDict()
_CACHE_SIZE = 32
_LOCK = threading.Lock()


def load_value(store: Store, digest: str) -> Any:
    """Decode the value stored under ``digest`` (verified), memoised per process.

    Values are kept decoded because some hold open resources (a video
    decoder's position), which makes sequential frame access cheap.
    """
    k = (str(store.root), digest)
    with _LOCK:
        if k in _CACHE:
            _CACHE.move_to_end(k)
            return _CACHE[k]
    value = decode(store.get_blob(digest))
    with _LOCK:
        _CACHE[k] = value
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    return value


def forget_values() -> None:
    """Drop memoised values (tests use it to force reads from disk)."""
    with _LOCK:
        _CACHE.clear()


@dataclass(frozen=True)
class FrameTask:
    """Compute ``frames`` [(t, params at t, style at t)] of op ``op``."""

    root: str
    op: str
    module: str  # imported first, so ops defined outside mcflow.nodes work in worker processes
    inputs: tuple[tuple[str, str], ...]  # (kind, data hash) per positional input; ("none", "") if unwired
    #                                       kind "size": a FrameSize input
    frames: tuple[tuple[int, dict, dict], ...]
    style_param: str | None = None


_STATS = {"read_s": 0.0, "compute_s": 0.0, "write_s": 0.0, "frames": 0}


def frame_stats(reset: bool = False) -> dict:
    """CPU seconds of this process while in :func:`compute_frames`: reading inputs from the store,
    computing, encoding and storing frames; and the frames it made (for ``bench/scale.py``)."""
    with _LOCK:
        out = dict(_STATS)
        if reset:
            _STATS.update(read_s=0.0, compute_s=0.0, write_s=0.0, frames=0)
    return out


def compute_frames(task: FrameTask) -> list[tuple[int, str, int]]:
    """Run a chunk of a per-frame op; store each frame; return (t, digest, size) per frame."""
    clock = time.process_time   # the whole process: llvmpipe rasterises in threads of its own
    c0 = clock()
    store = Store(task.root)
    set_active_store(store)
    importlib.import_module(task.module)
    op = REGISTRY[task.op]  # registered by importing its module
    values = [load_value(store, h) if kind != "none" else None for kind, h in task.inputs]
    out = []
    spent = {"read_s": 0.0, "compute_s": 0.0, "write_s": 0.0}
    for t, params, style in task.frames:
        args = [v.get(t) if kind == "frame" else v.size(t) if kind == "size" else v
                for (kind, _), v in zip(task.inputs, values)]
        kwargs = dict(params)
        if task.style_param:
            kwargs[task.style_param] = style
        c1 = clock()
        try:
            frame = op.fn(t, *args, **kwargs)
        except (ValueError, OSError) as e:   # bad input: say which frame, on any executor
            if type(e) in (ValueError, OSError) and len(e.args) == 1 and f"frame {t}" not in str(e):
                raise type(e)(f"frame {t}: {e}") from e
            raise
        c2 = clock()
        blob = encode_frame(frame)
        out.append((t, store.put_blob(blob), len(blob)))
        c3 = clock()
        spent["read_s"] += c1 - c0
        spent["compute_s"] += c2 - c1
        spent["write_s"] += c3 - c2
        c0 = c3
    with _LOCK:
        for k, v in spent.items():
            _STATS[k] += v
        _STATS["frames"] += len(out)
    return out


class Checkpoints:
    """Partial results of one run of a whole-clip node, kept in the store under the node's key.

    Injected into ops that declare a ``Checkpoint`` param.  An op saves what it finished with
    ``put(name, value)`` (per feature, per chunk of frames) and asks ``get(name)`` first, so a
    run killed half-way resumes where it was; the same key means the same inputs, params and
    code, so a saved part is exactly what the op would compute again.  The engine drops the
    records once the node's result is stored.
    """

    def __init__(self, store: Store, key: str, *, executor=None, inputs: tuple[str, ...] = (), values=(),
                 progress=None):
        self.store, self.key = store, key
        self._names: set[str] = set()
        # For map: the run's executor, the node's inputs as data hashes ("" unwired) and as values, and
        # its progress-bar factory (a bar of the tasks in flight on the workers).
        self.executor, self.inputs, self.values, self.progress = executor, tuple(inputs), list(values), progress

    @property
    def spread(self) -> bool:
        """Whether :meth:`map` runs its parts on worker processes (else here, one after another)."""
        return self.executor is not None and not self.executor.shares_process

    def map(self, fn, items) -> Iterator:
        """``fn(item, *the node's inputs)`` for each item, yielded in order as each is done (so the op
        can keep each at once): one task each on the run's worker processes where it has them (a
        process pool, a Dask cluster; a task reads the inputs from the store), else here.  ``fn``
        must be a module-level function.  What it says (warnings) and reads
        (:func:`mcflow.reads.note_read`) count as the node's own."""
        from ..log import warn
        from ..reads import note_read

        items = list(items)
        if not self.spread or len(items) < 2:
            yield from (fn(item, *self.values) for item in items)
            return
        tasks = [PartTask(str(self.store.root), fn, item, self.inputs) for item in items]
        bar = self.progress(len(tasks), "task") if self.progress is not None else None
        try:
            for value, said, read in self.executor.map(compute_part, tasks):
                for message in said:
                    warn(message)
                for path in read:
                    note_read(path)
                if bar is not None:
                    bar.update(1)
                yield value
        finally:
            if bar is not None:
                bar.close()

    def _key(self, name: str) -> str:
        from ..hashing import hash_struct

        return hash_struct(["mcflow.Checkpoint/1", self.key, name])

    def get(self, name: str, default: Any = None) -> Any:
        from .store import CorruptEntry

        self._names.add(name)
        rec = self.store.get_record(self._key(name))
        if rec is None:
            return default
        try:
            return decode(self.store.get_blob(rec.data))
        except CorruptEntry:
            return default

    def put(self, name: str, value: Any) -> None:
        from .codec import encode
        from .store import Record

        self._names.add(name)
        data = self.store.put_blob(encode(value))
        self.store.put_record(Record(self._key(name), data, "checkpoint"))

    def put_blob(self, data: bytes) -> str:
        """Keep ``data`` as a blob of the op's result (which lists it in ``__mcflow_refs__``, so the
        cache keeps it with the result); return its digest."""
        return self.store.put_blob(data)

    def clear(self) -> None:
        for name in self._names:
            self.store.drop_record(self._key(name))
        self._names.clear()


@dataclass(frozen=True)
class PartTask:
    """One part of a whole-clip node (see :meth:`Checkpoints.map`): ``fn(item, *inputs)``."""

    root: str
    fn: Any
    item: Any
    inputs: tuple[str, ...]


def compute_part(task: PartTask):
    """In a worker: (the part's value, the warnings it said, the files it read)."""
    from ..log import collect
    from ..reads import collect_reads

    store = Store(task.root)
    set_active_store(store)
    values = [load_value(store, h) if h else None for h in task.inputs]
    with collect() as said, collect_reads() as read:
        value = task.fn(task.item, *values)
    return value, list(said), sorted(read)
