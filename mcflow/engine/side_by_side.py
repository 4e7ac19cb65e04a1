"""Independent nodes side by side on a cluster: whole-clip nodes as tasks, as soon as their inputs are known.

With an executor that can ``submit`` (Dask), the runner does not run the graph one node after
another: every node whose inputs are computed and whose result is not cached is started at once,
so ``depth``, ``collisions``, ``trails`` and ``background`` (all fed by ``track``) run on different
workers at the same time.  A whole-clip node runs in a worker as a :class:`WholeTask`: it reads
its inputs from the store, writes its result blob there and returns the digest with the warnings
it said and the files it read; the runner writes the record, as it does for a node run here.
Per-frame nodes are split into chunks of frames (``executor.map``) and sinks (they write the
user's files) run in this process, while the whole-clip tasks already started go on; so does a
whole-clip node with nothing to run beside it (a chain: ``source -> camera -> track``), which is
quicker here, with the values this process holds, than in a worker that must read them again.

Keys, blobs and records are exactly those of a serial run: only where and when the work happens
changes.
"""

from __future__ import annotations

import importlib
import time
from dataclasses import dataclass
from typing import Any

from ..log import collect
from ..reads import collect_reads
from .plan import user_errors


@dataclass(frozen=True)
class WholeTask:
    """Run whole-clip op ``op`` of node ``node`` on the stored values ``inputs`` (data hashes; "" if unwired)."""

    root: str
    node: str
    op: str
    module: str
    key: str
    inputs: tuple[str, ...]
    params: dict
    style: dict
    code: str


def compute_whole(task: WholeTask) -> tuple[str, tuple, list[str], list[str]]:
    """In a worker: run the node, store its result; (data hash, refs, warnings said, files read)."""
    from ..op import REGISTRY
    from .codec import encode
    from .frames import set_active_store
    from .progress import ProgressFactory
    from .store import Store
    from .worker import Checkpoints, load_value

    store = Store(task.root)
    set_active_store(store)
    importlib.import_module(task.module)
    op = REGISTRY[task.op]
    args = [load_value(store, h) if h else None for h in task.inputs]
    checkpoints = Checkpoints(store, task.key, values=args)   # its parts run here, in this worker
    injected = {"style": task.style, "progress": ProgressFactory(enabled=False).bind(task.node),
                "checkpoint": checkpoints, "code": task.code}
    kwargs = dict(task.params)
    for pname, what in op.inject.items():
        kwargs[pname] = injected[what]
    with collect() as said, collect_reads() as read:
        out = op.fn(*args, **kwargs)
    refs = tuple(tuple(r) for r in out.__mcflow_refs__()) if hasattr(out, "__mcflow_refs__") else ()
    data = store.put_blob(encode(out))
    checkpoints.clear()   # a kill before the runner's record only costs the node's time again
    return data, refs, list(said), sorted(read)


def can_submit(runner, name: str) -> bool:
    """Whether node ``name`` may run in a worker: a whole-clip op that writes no user file."""
    op = runner.op_of(name)
    return not op.per_frame and not op.sink


def run_side_by_side(runner, names: list[str], report) -> None:
    """Run ``names`` (in topological order) with every independent miss in flight at once."""
    running: dict[Any, tuple[str, Any, float]] = {}   # future -> (node, its plan, start time)
    try:
        _loop(runner, names, report, running)
    except BaseException:   # a failing node, Ctrl-C: the tasks still in flight are not wanted
        runner.executor.cancel(list(running))
        raise


def _loop(runner, names: list[str], report, running: dict) -> None:
    executor = runner.executor
    pending = list(names)
    missed: set[str] = set()   # planned, not in the cache: computed here or in a worker

    def ready(name: str) -> bool:
        return all(src in runner.data for src in runner.graph.nodes[name].inputs.values())

    while pending or running:
        started = False
        for name in [n for n in pending if ready(n) and n not in missed]:
            if runner.run_cached(name, report):
                pending.remove(name)
                started = True
            else:
                missed.add(name)
        if started:
            continue
        todo = [n for n in pending if ready(n)]
        alone = len(todo) == 1 and not running   # nothing to run beside it: here, with this process's values
        for name in [] if alone else [n for n in todo if can_submit(runner, n)]:
            planned = runner.planned[name]
            running[executor.submit(compute_whole, whole_task(runner, name, planned))] = (
                name, planned, time.perf_counter())
            pending.remove(name)
        local = next((n for n in pending if ready(n)), None)
        if local is not None:   # a per-frame node or a sink: here, while the tasks started go on
            pending.remove(local)
            runner.run_node(local, names, report)
            continue
        for future in executor.first_done(list(running)):
            name, planned, t0 = running.pop(future)
            op = runner.op_of(name)
            with user_errors(name, op):
                data, refs, said, read = future.result()
            rep = report.nodes[name]
            runner.keep_record(name, planned, data, refs, said, set(read), None, rep, report)
            rep.data = data
            rep.seconds += time.perf_counter() - t0


def whole_task(runner, name: str, planned) -> WholeTask:
    from ..hashing import hash_struct

    op, spec = runner.op_of(name), runner.graph.nodes[name]
    inputs = tuple(runner.data[spec.inputs[i.name]] if i.name in spec.inputs else "" for i in op.inputs)
    return WholeTask(str(runner.store.root), name, op.name, op.module, planned.key, inputs, planned.params,
                     planned.style, hash_struct(["mcflow.OpCode/1", *runner.base(op)[2:]]))
