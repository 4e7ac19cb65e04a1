"""Streaming: a chain of per-frame nodes run frame by frame into the sink that writes them.

Run one node after another, a restyle renders every frame, stores it, then composites every frame
(reading each layer back), stores that, then encodes every frame (reading each back), on one core.
Here, when a per-frame node has frames to compute and its output flows through per-frame nodes into
a sink (``render -> composite -> write_video``), frame ``t`` goes through the whole chain before
frame ``t + 1``:

- each node's frame ``t`` is looked up by its key as usual (a frame key needs the digest of the
  frame it is made from, so every node but the last stores its frame before the next is keyed: a
  cue layer keeps only its box, see :func:`~mcflow.engine.frames.encode_frame`), computed only on a
  miss, and handed on as an array, never decoded back;
- the last node's frames go to the sink as arrays while a background thread compresses and stores
  them (zlib and hashing release the GIL);
- the sink runs in its own thread, reading frames as they come (the encoder's work overlaps the
  GL work of the next frames), with at most :data:`AHEAD` frames held in memory.

Keys, stored frames, records and reports are exactly those of the node-by-node run; only the order
of the work changes. The sink runs before its input's key is known: where the chain's frames come
out as they were, it writes the same bytes again. An error anywhere stops every stage: the sink's
writer discards its partial file, and the frames already stored stay (a rerun resumes from them).
GL ops of the chain run in this thread (its one context); a sink that needs GL or a checkpoint,
and a chain whose inputs are not all computed yet, run node by node.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

from ..op import Frames
from .frames import decode_frame, encode_frame
from .plan import user_errors
from .store import Record
from .worker import load_value

AHEAD = 6   # frames the chain may run ahead of the sink (each held as an array)
AHEAD_MIN = 48   # missing frames of a GL first node worth a helper process


class StreamStopped(Exception):
    """Raised in the sink's thread when the chain failed or was interrupted."""


def chain_of(runner, start: str, names: list[str]) -> tuple[list[str], str] | None:
    """The per-frame nodes that stream from ``start`` and the sink at their end, or None.

    Each node after ``start`` is the one per-frame consumer of the node before it (taking it as a
    frame input); the sink takes the last one as its only frame sequence. Every other input of them
    must be computed already (``runner.data``).
    """
    if not runner.executor.shares_process:
        return None
    wanted = set(names)
    chain = [start]

    def consumers(node):
        return [n for n in names if n in wanted and node in runner.graph.nodes[n].inputs.values()]

    def ready(node, inside):
        return all(src in runner.data or src in inside for src in runner.graph.nodes[node].inputs.values())

    while True:
        nxt = [n for n in consumers(chain[-1]) if runner.op_of(n).per_frame]
        if len(nxt) != 1 or not ready(nxt[0], chain):
            break
        op = runner.op_of(nxt[0])
        wired = {i.name: runner.graph.nodes[nxt[0]].inputs.get(i.name) for i in op.inputs}
        if not any(wired[i.name] == chain[-1] for i in op.inputs if i.kind == "frame"):
            break
        chain.append(nxt[0])
    for sink in consumers(chain[-1]):
        op = runner.op_of(sink)
        frames_in = [i for i in op.inputs if i.kind == "frames" and i.name in runner.graph.nodes[sink].inputs]
        if (op.sink and not op.per_frame and not op.gl and "checkpoint" not in op.inject.values()
                and len(frames_in) == 1 and runner.graph.nodes[sink].inputs[frames_in[0].name] == chain[-1]
                and ready(sink, chain)):
            return chain, sink
    return None


@dataclass
class _Slot:
    array: Any = None
    digest: Future | str | None = None


@dataclass
class Feed(Frames):
    """The last chain node's frames as the sink sees them: ``get(t)`` waits until frame ``t`` is made."""

    info: dict
    n: int
    store: Any
    slots: dict = field(default_factory=dict)
    error: BaseException | None = None
    sink_error: BaseException | None = None
    sink_done: bool = False
    cond: threading.Condition = field(default_factory=threading.Condition)

    def __len__(self) -> int:
        return self.n

    def frame_hash(self, t: int) -> str:
        raise RuntimeError("a streamed frame has no hash until it is stored")

    def put(self, t: int, array, digest) -> None:
        with self.cond:
            while not (self.error or self.sink_error or self.sink_done) and \
                    sum(s.array is not None for s in self.slots.values()) >= AHEAD:
                self.cond.wait(0.5)
            if self.sink_error is not None:
                raise StreamStopped("the sink failed")
            self.slots[t] = _Slot(None if self.sink_done else array, digest)
            self.cond.notify_all()

    def get(self, t: int):
        if not 0 <= t < self.n:
            raise IndexError(t)
        with self.cond:
            while t not in self.slots and self.error is None:
                self.cond.wait(0.5)
            if self.error is not None:
                raise StreamStopped("the frames feeding this node stopped") from self.error
            slot = self.slots[t]
            for u, s in self.slots.items():   # a sink reads forwards: frames before t are let go
                if u < t - 1 and s.array is not None:
                    s.array = None
            self.cond.notify_all()
            if slot.array is not None:
                return slot.array
            digest = slot.digest
        digest = digest.result() if isinstance(digest, Future) else digest
        return decode_frame(self.store.get_blob(digest))

    def stop(self, error: BaseException) -> None:
        with self.cond:
            self.error = error
            self.cond.notify_all()


class _Sink(threading.Thread):
    def __init__(self, runner, name: str, feed: Feed, feed_of: str):
        super().__init__(name=f"mcflow-sink-{name}", daemon=True)
        self.runner, self.node, self.feed, self.feed_of = runner, name, feed, feed_of
        _, self.params, _, self.style = runner.settings(name)
        self.result = self.error = None
        self.seconds = 0.0

    def run(self) -> None:
        runner, spec = self.runner, self.runner.graph.nodes[self.node]
        t0 = time.perf_counter()
        try:
            args = [self.feed if spec.inputs.get(i.name) == self.feed_of else
                    load_value(runner.store, runner.data[spec.inputs[i.name]]) if i.name in spec.inputs else None
                    for i in runner.op_of(self.node).inputs]
            self.result = runner.call_whole(self.node, args, self.params, self.style)
        except BaseException as e:   # handed to the main thread, which raises it
            self.error = e
        finally:
            self.seconds = time.perf_counter() - t0
            with self.feed.cond:
                self.feed.sink_error, self.feed.sink_done = self.error, True
                self.feed.cond.notify_all()


def run_chain(runner, chain: list[str], sink: str, reports: dict, report, missing: list[int]) -> None:
    """Compute ``chain``'s missing frames and run ``sink`` on the last one's, as one pipeline
    (``missing``: the frames of the first node not in the cache)."""
    store = runner.store
    first = runner.planned[chain[0]]
    n = len(first.frame_keys)
    keyers = {name: runner.frame_keyer(name, runner.data) for name in chain[1:]}
    outside = {}   # frame inputs from outside the chain: node -> [(input, value)]
    for name in chain:
        spec, op = runner.graph.nodes[name], runner.op_of(name)
        outside[name] = [(i.name, load_value(store, runner.data[spec.inputs[i.name]]))
                         for i in op.inputs if i.kind == "frame" and spec.inputs.get(i.name) not in chain]
    digests = {name: [None] * n for name in chain}
    sizes = {name: [0] * n for name in chain}
    computed = dict.fromkeys(chain, 0)
    info = dict(runner.frames_info(chain[0]))
    feed = Feed(info, n, store)
    thread = _Sink(runner, sink, feed, chain[-1])
    seconds = dict.fromkeys(chain, 0.0)
    ahead = _Ahead(runner, chain[0], first, missing)   # starts the helper process, if any, first
    pool = ThreadPoolExecutor(1, thread_name_prefix="mcflow-store")
    pending: deque = deque()
    bars = {name: runner.progress.bar(name, n) for name in chain}
    thread.start()
    try:
        for t in range(n):
            arrays: dict[str, Any] = {}
            for i, name in enumerate(chain):
                key, (params, style) = (first.frame_keys[t], first.frame_params[t]) if i == 0 else keyers[name](
                    t, _frame_hashes(runner, name, chain, digests, outside, t))
                if i == 0 and ahead.has(t):
                    t0 = time.perf_counter()
                    digests[name][t], sizes[name][t] = ahead.take(t)
                    seconds[name] += time.perf_counter() - t0
                    computed[name] += 1
                    report.events.append(("frame", name, t))
                    continue
                rec = store.get_record(key)
                last = i == len(chain) - 1
                if rec is not None:
                    digests[name][t], sizes[name][t] = rec.data, store.blob_size(rec.data)
                    if last:
                        feed.put(t, None, rec.data)
                    continue
                t0 = time.perf_counter()
                out = _compute(runner, name, chain, arrays, digests, outside, params, style, t)
                seconds[name] += time.perf_counter() - t0
                computed[name] += 1
                report.events.append(("frame", name, t))
                if last:
                    fut = pool.submit(_keep, store, key, out)
                    pending.append((t, fut))
                    feed.put(t, out, fut)
                else:
                    arrays[name] = out
                    digests[name][t], sizes[name][t] = _keep(store, key, out)
            for bar in bars.values():
                bar.update(1)
            while pending and (pending[0][1].done() or len(pending) > AHEAD):
                u, fut = pending.popleft()
                digests[chain[-1]][u], sizes[chain[-1]][u] = fut.result()
        for u, fut in pending:
            digests[chain[-1]][u], sizes[chain[-1]][u] = fut.result()
    except BaseException as e:
        ahead.close(cancel=True)
        feed.stop(e)
        thread.join()
        pool.shutdown(wait=True)   # frames made are kept: storing the few in flight is quick
        if isinstance(e, StreamStopped) and thread.error is not None:
            raise thread.error from None
        raise
    finally:
        for bar in bars.values():
            bar.close()
    ahead.close()
    pool.shutdown(wait=True)
    thread.join()
    if thread.error is not None:
        raise thread.error
    for name in chain:
        key = first.key if name == chain[0] else None
        if key is None:
            runner.planned[name] = runner.plan(name, runner.data)
            key = runner.planned[name].key
        runner.keep_frames(name, key, digests[name], sizes[name], computed[name], reports[name], report)
        reports[name].seconds += seconds[name]
    runner.planned[sink] = planned = runner.plan(sink, runner.data)
    runner.keep_whole(sink, planned, *thread.result, reports[sink], report)
    reports[sink].seconds += thread.seconds


class _Ahead:
    """The first node's missing frames computed in a helper process, ahead of the chain.

    Where the runner may use a helper (``runner.helpers``), the first node uses the GL and at least
    :data:`AHEAD_MIN` of its frames are missing (below that, starting a process costs more than it
    saves), its frames are computed in chunks by one worker process (its own GL context) while this
    thread composites and feeds the sink: the two cores work at once. The frames come back as
    digests of stored blobs (a cue layer is a few KB), in order.
    """

    def __init__(self, runner, name: str, planned, missing: list[int]):
        self.runner, self.name, self.planned = runner, name, planned
        self.done: dict[int, tuple[str, int]] = {}
        self.missing: set[int] = set()
        self.pool = self.results = None
        if runner.helpers < 1 or not runner.op_of(name).gl or len(missing) < AHEAD_MIN:
            return
        from .executors import ProcessExecutor
        from .worker import compute_frames

        self.missing = set(missing)
        self.pool = ProcessExecutor(1)
        self.results = self.pool.map(compute_frames, runner.frame_tasks(name, planned, missing))

    def has(self, t: int) -> bool:
        return t in self.missing

    def take(self, t: int) -> tuple[str, int]:
        while t not in self.done:
            with user_errors(self.name, self.runner.op_of(self.name)):
                chunk = next(self.results)
            for u, digest, size in chunk:
                self.runner.store.put_record(Record(self.planned.frame_keys[u], digest, "frame"))
                self.done[u] = (digest, size)
        return self.done.pop(t)

    def close(self, cancel: bool = False) -> None:
        if self.pool is not None:
            self.pool.close(cancel=cancel)
            self.pool = None


def _frame_hashes(runner, name, chain, digests, outside, t) -> list:
    spec, op = runner.graph.nodes[name], runner.op_of(name)
    values = dict(outside[name])
    return [[i.name, digests[spec.inputs[i.name]][t] if spec.inputs[i.name] in chain else values[i.name].frame_hash(t)]
            for i in op.inputs if i.kind == "frame"]


def _compute(runner, name, chain, arrays, digests, outside, params, style, t):
    spec, op = runner.graph.nodes[name], runner.op_of(name)
    values = dict(outside[name])
    args = []
    for i in op.inputs:
        src = spec.inputs.get(i.name)
        if i.kind == "frame" and src in chain:
            if src not in arrays:   # cached upstream, computed here: read it once
                arrays[src] = decode_frame(runner.store.get_blob(digests[src][t]))
            args.append(arrays[src].shape[:2] if i.size_only else arrays[src])
        elif i.kind == "frame":
            args.append(values[i.name].size(t) if i.size_only else values[i.name].get(t))
        else:
            args.append(load_value(runner.store, runner.data[src]) if src else None)
    kwargs = dict(params)
    style_param = next((p for p, w in op.inject.items() if w == "style"), None)
    if style_param:
        kwargs[style_param] = style
    with user_errors(name, op):
        return op.fn(t, *args, **kwargs)


def _keep(store, key: str, image) -> tuple[str, int]:
    blob = encode_frame(image)
    digest = store.put_blob(blob)
    store.put_record(Record(key, digest, "frame"))
    return digest, len(blob)
