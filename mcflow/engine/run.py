"""Running a graph: keys, cache hits and misses, early cutoff, per-frame ops.

A node's key is ``hash_struct(["mcflow.Node/1", op, version, code, files,
params, style, input data hashes])``.  Its output is stored once, and its
*data* hash (the blob's content hash) is what downstream keys see, so an
upstream recompute that yields identical bytes stops there (early cutoff).

A per-frame op has one key per frame ``t`` built from the params and style
resolved at ``t``, the hash of frame ``t`` of each ``Frame`` input and the
data hash of every other input; an edit that changes frames 40-80 recomputes
exactly those frames.  A key over all frame keys lets a fully cached node be
recognised with one lookup.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import code, stream
from .codec import encode
from .executors import Executor, SerialExecutor
from .frames import StoredFrames, set_active_store
from ..hashing import hash_struct
from ..op import Op
from .graph import Graph, resolved_params
from .progress import ProgressFactory
from ..op import path_kind
from ..log import collect, warn
from ..reads import collect_reads
from .outputs import OutputError, Place, check_outputs
from .store import CorruptEntry, NotACache, Record, Store
from .worker import Checkpoints, FrameTask, compute_frames, load_value
from .plan import Planned, Planner, RunError, user_errors  # noqa: F401 - RunError and Planned are part of this module's API

CHUNK = 8
CODE_MEMO = hash_struct(["mcflow.CodeMemo/1"])   # the parsed op code, kept beside the run manifests


@dataclass
class NodeReport:
    status: str = "cached"
    seconds: float = 0.0
    frames_computed: int = 0
    frames_cached: int = 0
    key: str = ""
    data: str = ""

    def to_json(self) -> dict:
        return {"status": self.status, "seconds": round(self.seconds, 6),
                "frames_computed": self.frames_computed, "frames_cached": self.frames_cached}


@dataclass
class Report:
    nodes: dict[str, NodeReport] = field(default_factory=dict)
    events: list[tuple] = field(default_factory=list)

    def to_json(self) -> dict:
        return {"nodes": {k: v.to_json() for k, v in self.nodes.items()}}

    def computed(self) -> list[str]:
        return [k for k, v in self.nodes.items() if v.status != "cached"]


class Runner(Planner):
    """Runs (part of) a graph against a store."""

    def __init__(self, graph: Graph, store: Store, executor: Executor | None = None,
                 progress: bool = False, helpers: int = 0):
        super().__init__(graph, store)
        self.executor = executor or SerialExecutor()
        self.helpers = helpers   # processes a stream may start to run its first node ahead (stream.py)
        self.progress = ProgressFactory(enabled=progress)
        self.data: dict[str, str] = {}
        self.planned: dict[str, Planned] = {}
        set_active_store(store)
        code.use_memo(store.get_json("runs", CODE_MEMO))

    # ------------------------------------------------------------------ public
    def run(self, targets: list[str] | None = None, *, also_writes: list[Place] = ()) -> Report:
        """Compute ``targets`` (default: every node) and what they need.

        Before anything runs, every output path of the nodes to run (and ``also_writes``: a
        report, an export) is checked against every input and the cache (see
        :mod:`mcflow.engine.outputs`).  A damaged cache entry is recomputed in the same run, with
        one warning each; only an entry that is damaged again once rewritten (a failing disk)
        stops the run.
        """
        names = self._closure(targets)
        report = Report()
        try:
            with self.store.using(), self.store.lock(hash_struct(["mcflow.Lock/1", str(self.graph.path)])):
                self.check_paths(names, list(also_writes))
                failed: set[str] = set()
                while True:
                    try:
                        self._run_once(names, report)
                        break
                    except CorruptEntry as e:
                        if e.digest in failed:
                            raise RunError(f"{e} again after it was rewritten; the disk under "
                                           f"{self.store.root} may be failing") from None
                        failed.add(e.digest)
                        warn(f"{e}; recomputing it")
                self._save_manifest(names)
                if code.new_memo_entries():   # keep the parsed code for the next run (old entries of edited files dropped)
                    self.store.put_json("runs", CODE_MEMO, code.memo_entries())
        except (NotACache, OutputError) as e:
            raise RunError(str(e)) from None
        return report

    # ------------------------------------------------------------------ paths
    def places(self, names: list[str]) -> tuple[list[Place], list[Place]]:
        """(outputs, inputs): the paths the nodes ``names`` write, and every path the graph reads."""
        outs, ins = [], [Place(self.graph.path, f"the graph file {self.graph.path.name}")]
        for name, spec in self.graph.nodes.items():
            op = self.op_of(name)
            params = resolved_params(op, spec)
            for k, p in op.params.items():
                v = params.get(k)
                kind = path_kind(p.annotation)
                if kind and isinstance(v, str):
                    place = Place(Path(v).absolute(), f"node '{name}' ({k}: {v})")
                    if kind == "file":
                        ins.append(place)
                    elif name in names:
                        outs.append(place)
        ins += [Place(Path(f), f"the style file {Path(f).name}") for f in self.graph.files]
        return outs, ins

    def check_paths(self, names: list[str], also_writes: list[Place] = ()) -> None:
        outs, ins = self.places(names)
        check_outputs(outs + list(also_writes), ins, cache=self.store.local_root, wrote=self.store.wrote)

    def value(self, name: str) -> Any:
        """The output of node ``name`` (computed by a previous :meth:`run`)."""
        return load_value(self.store, self.data[name])

    # ------------------------------------------------------------------ planning
    def _closure(self, targets: list[str] | None) -> list[str]:
        if not targets:
            return list(self.graph.order)
        need: set[str] = set()
        todo = list(targets)
        while todo:
            n = todo.pop()
            if n not in need:
                need.add(n)
                todo.extend(self.graph.nodes[n].inputs.values())
        return [n for n in self.graph.order if n in need]

    # ------------------------------------------------------------------ running
    def _run_once(self, names: list[str], report: Report) -> None:
        if callable(getattr(self.executor, "submit", None)):   # a cluster: independent nodes side by side
            from .side_by_side import run_side_by_side

            run_side_by_side(self, names, report)
            return
        streamed: set[str] = set()
        for name in names:
            if name not in streamed and not self.run_cached(name, report):
                streamed.update(self.run_node(name, names, report))

    def run_cached(self, name: str, report: Report) -> bool:
        """Plan node ``name`` (its inputs known); take its result from the cache if it is there."""
        t0 = time.perf_counter()
        op = self.op_of(name)
        planned = self.planned[name] = self.plan(name, self.data)
        rep = report.nodes.setdefault(name, NodeReport())
        rep.key = planned.key
        rec = planned.record
        if not (rec is not None and (not op.sink or self.outputs_intact(rec)) and self.reads_intact(rec)):
            return False
        self._check_value(rec)
        self.store.touch(planned.key)
        self.data[name] = rec.data
        for message in (rec.extra or {}).get("warnings", ()):
            warn(f"{message} (node '{name}', cached)")
        if op.per_frame and rep.status == "cached":
            rep.frames_cached = len(planned.frame_keys)
        report.events.append(("cached", name))
        rep.data = rec.data
        rep.seconds += time.perf_counter() - t0
        return True

    def run_node(self, name: str, names: list[str], report: Report) -> list[str]:
        """Compute planned node ``name`` here (per-frame chunks on the executor); the nodes a stream ran
        with it, besides it."""
        t0 = time.perf_counter()
        op, planned, rep = self.op_of(name), self.planned[name], report.nodes[name]
        if op.per_frame and (found := self._stream(name, names, planned, report)):
            rep.data = self.data[name]   # each streamed node's report holds its own share of the time
            return found
        if op.per_frame:
            self._run_frames(name, op, planned, rep, report)
        else:
            self._run_whole(name, op, planned, rep, report)
        rep.data = self.data[name]
        rep.seconds += time.perf_counter() - t0
        return []

    def _stream(self, name: str, names: list[str], planned: Planned, report: Report) -> list[str]:
        """Run ``name`` with the per-frame nodes and the sink it feeds as one pipeline
        (:mod:`mcflow.engine.stream`); the nodes it ran besides ``name``, none where it does not apply."""
        found = stream.chain_of(self, name, names)
        missing = [t for t, k in enumerate(planned.frame_keys) if self.store.get_record(k) is None] if found else []
        if not missing:
            return []
        chain, sink = found
        reps = {n: report.nodes.setdefault(n, NodeReport()) for n in chain + [sink]}
        stream.run_chain(self, chain, sink, reps, report, missing)
        for n in chain[1:] + [sink]:
            reps[n].key, reps[n].data = self.planned[n].key, self.data[n]
        return chain[1:] + [sink]

    def _check_value(self, rec: Record) -> None:
        if rec.kind == "value":  # small analysis values: checksum verified on every hit, not only on read
            self.store.get_blob(rec.data)

    def content_of(self, path: str) -> str | None:
        """Content hash of a file an op read, or None where there is none (absent, unreadable)."""
        try:
            return self.store.file_hash(path)
        except (OSError, ValueError):
            return None

    def reads_intact(self, rec: Record) -> bool:
        """Whether every extra file the op read (see :mod:`mcflow.reads`) is as it was."""
        return all(self.content_of(p) == h for p, h in ((rec.extra or {}).get("reads") or {}).items())

    def outputs_intact(self, rec: Record) -> bool:
        for path, digest in (rec.extra or {}).get("outputs", {}).items():
            try:
                if self.store.file_hash(path) != digest:
                    return False
            except (FileNotFoundError, NotADirectoryError):
                return False
        return True

    def _inputs(self, name: str, op: Op) -> list:
        spec = self.graph.nodes[name]
        return [load_value(self.store, self.data[spec.inputs[i.name]]) if i.name in spec.inputs else None
                for i in op.inputs]

    def _run_whole(self, name: str, op: Op, planned: Planned, rep: NodeReport, report: Report) -> None:
        spec, args = self.graph.nodes[name], self._inputs(name, op)
        digests = tuple(self.data[spec.inputs[i.name]] if i.name in spec.inputs else "" for i in op.inputs)
        checkpoints = Checkpoints(self.store, planned.key, executor=self.executor, inputs=digests, values=args,
                                  progress=self.progress.bind(name))
        out, said, read = self.call_whole(name, args, planned.params, planned.style, checkpoints)
        self.keep_whole(name, planned, out, said, read, rep, report)
        checkpoints.clear()

    def call_whole(self, name: str, args: list, params: dict, style: dict, checkpoints=None):
        """Run whole-clip node ``name`` on ``args``: (its output, the warnings it said, the files it read)."""
        op = self.op_of(name)
        kwargs = dict(params)
        injected = {"style": style, "progress": self.progress.bind(name), "checkpoint": checkpoints,
                    "code": hash_struct(["mcflow.OpCode/1", *self.base(op)[2:]])}
        for pname, what in op.inject.items():
            kwargs[pname] = injected[what]
        with user_errors(name, op), collect() as said, collect_reads() as read:
            out = op.fn(*args, **kwargs)
        return out, said, read

    def keep_whole(self, name: str, planned: Planned, out, said, read, rep: NodeReport, report: Report) -> None:
        """Store what :meth:`call_whole` gave under the node's key (a sink: with its output files)."""
        op = self.op_of(name)
        refs = tuple(tuple(r) for r in out.__mcflow_refs__()) if hasattr(out, "__mcflow_refs__") else ()
        outs = {}
        if op.sink:
            for k, p in op.params.items():
                if path_kind(p.annotation) == "out" and planned.params.get(k):
                    path = planned.params[k]
                    if Path(path).exists():   # an optional picture may be left out by the op
                        outs[path] = self.store.file_hash(path)
                        self.store.put_output(path, outs[path])
        data = self.store.put_blob(encode(out))
        self.keep_record(name, planned, data, refs, said, read, outs if op.sink else None, rep, report)

    def keep_record(self, name: str, planned: Planned, data: str, refs: tuple, said, read, outputs: dict | None,
                    rep: NodeReport, report: Report) -> None:
        """Record whole-clip node ``name``'s stored result ``data`` (computed here or in a worker)."""
        extra: dict = {}
        if said:
            extra["warnings"] = list(said)
        if read:
            extra["reads"] = {p: self.content_of(p) for p in sorted(read)}
        if outputs is not None:
            extra["outputs"] = outputs
        self.store.put_record(Record(planned.key, data, "value", tuple(tuple(r) for r in refs), extra or None))
        self.data[name] = data
        rep.status = "computed"
        report.events.append(("computed", name))

    def _run_frames(self, name: str, op: Op, planned: Planned, rep: NodeReport, report: Report) -> None:
        n = len(planned.frame_keys)
        digests: list[str | None] = [None] * n
        sizes = [0] * n
        missing = []
        for t, k in enumerate(planned.frame_keys):
            rec = self.store.get_record(k)
            if rec is not None:
                digests[t], sizes[t] = rec.data, self.store.blob_size(rec.data)
            else:
                missing.append(t)
        tasks = self.frame_tasks(name, planned, missing)
        executor = self.executor
        if op.gl and executor.shares_process and executor.jobs > 1:
            executor = SerialExecutor()  # one GL context per process: threads cannot share it
        bar = self.progress.bar(name, len(missing))
        try:
            with user_errors(name, op):
                for results in executor.map(compute_frames, tasks):
                    for t, digest, size in results:
                        self.store.put_record(Record(planned.frame_keys[t], digest, "frame"))
                        digests[t], sizes[t] = digest, size
                        report.events.append(("frame", name, t))
                    bar.update(len(results))
        finally:
            bar.close()
        self.keep_frames(name, planned.key, digests, sizes, len(missing), rep, report)

    def frame_tasks(self, name: str, planned: Planned, missing: list[int]) -> list[FrameTask]:
        """The frames ``missing`` of per-frame node ``name`` as tasks of :data:`CHUNK` frames."""
        op, spec = self.op_of(name), self.graph.nodes[name]
        ins = tuple(("size" if i.size_only else i.kind, self.data[spec.inputs[i.name]]) if i.name in spec.inputs
                    else ("none", "") for i in op.inputs)
        style_param = next((p for p, w in op.inject.items() if w == "style"), None)
        return [FrameTask(str(self.store.root), op.name, op.module, ins,
                          tuple((t, *planned.frame_params[t]) for t in missing[i:i + CHUNK]), style_param)
                for i in range(0, len(missing), CHUNK)]

    def frames_info(self, name: str) -> dict:
        """The info of per-frame node ``name``'s output: its first frame input's, and its length."""
        op, spec = self.op_of(name), self.graph.nodes[name]
        first_input = next(i for i in op.inputs if i.kind == "frame")
        src = load_value(self.store, self.data[spec.inputs[first_input.name]])
        info = dict(getattr(src, "info", {}) or {})
        info["frames"] = len(src)
        return info

    def keep_frames(self, name: str, key: str, digests: list, sizes: list, computed: int, rep: NodeReport,
                    report: Report) -> None:
        """Store per-frame node ``name``'s frame sequence under ``key`` (its frames are stored already)."""
        out = StoredFrames(info=self.frames_info(name), digests=tuple(digests), sizes=tuple(sizes))
        data = self.store.put_blob(encode(out))
        self.store.put_record(Record(key, data, "frames", tuple(out.__mcflow_refs__())))
        self.data[name] = data
        rep.frames_computed += computed
        rep.frames_cached = len(digests) - rep.frames_computed
        rep.status = "computed" if rep.frames_cached == 0 else "partial"
        report.events.append(("computed", name))

    # ------------------------------------------------------------------ manifest
    def manifest_name(self) -> str:
        return hash_struct(["mcflow.Graph/1", str(self.graph.path)])

    def _save_manifest(self, names: list[str]) -> None:
        old = self.store.get_json("runs", self.manifest_name()) or {}
        nodes = dict(old.get("nodes", {}))
        for name in names:
            op = self.op_of(name)
            spec = self.graph.nodes[name]
            planned = self.planned[name]
            nodes[name] = {"op": op.name, "code": self.base(op)[2:], "params": planned.params,
                           "style": planned.style, "key": planned.key, "data": self.data[name],
                           "inputs": {k: self.data[v] for k, v in spec.inputs.items()},
                           "frames": len(planned.frame_keys) if planned.frame_keys else None}
        self.store.put_json("runs", self.manifest_name(), {"graph": str(self.graph.path), "nodes": nodes})
