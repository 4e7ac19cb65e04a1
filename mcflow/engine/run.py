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

import contextlib
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import keyframes
from . import code
from .code import files_hash, module_hash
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

CHUNK = 8


class RunError(Exception):
    """A user error found while running (a missing input file, a failing op)."""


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


@dataclass
class Planned:
    """What planning found for one node (shared by run and explain)."""

    key: str
    params: dict[str, Any]
    style: dict[str, Any]
    frame_keys: list[str] | None = None
    frame_params: list[tuple[dict, dict]] | None = None
    record: Record | None = None


class Runner:
    """Runs (part of) a graph against a store."""

    def __init__(self, graph: Graph, store: Store, executor: Executor | None = None,
                 progress: bool = False):
        self.graph = graph
        self.store = store
        self.executor = executor or SerialExecutor()
        self.progress = ProgressFactory(enabled=progress)
        self.ops = graph.ops
        self.data: dict[str, str] = {}
        self.planned: dict[str, Planned] = {}
        self._bases: dict[str, list] = {}   # op name -> code identity, worked out once per run
        set_active_store(store)
        code.use_memo(store.get_json("memo", "code"))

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
                fresh = code.new_memo_entries()
                if fresh:   # keep the parsed code for the next run (old entries of edited files dropped)
                    self.store.put_json("memo", "code", code.memo_entries())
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
        check_outputs(outs + list(also_writes), ins, cache=self.store.root, wrote=self.store.wrote)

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

    def op_of(self, name: str) -> Op:
        return self.ops[self.graph.nodes[name].op]

    def base(self, op: Op) -> list:
        if op.name not in self._bases:
            self._bases[op.name] = [op.name, op.version, module_hash(op.module),
                                    files_hash(op.files() if op.files else [])]
        return list(self._bases[op.name])

    def _canon(self, op: Op, params: dict, node: str) -> dict:
        out = {}
        for k, v in params.items():
            kind = path_kind(op.params[k].annotation)
            if kind == "file" and isinstance(v, str):
                p = Path(v).absolute()
                where = f"{self.graph.path.name}:{self.graph.nodes[node].line}: node '{node}': param '{k}'"
                try:
                    found = p.exists()
                except OSError as e:   # a name too long for the filesystem, say
                    raise RunError(f"{where}: cannot use {v!r}: {e.strerror or e}") from None
                if not found:
                    raise RunError(f"{where}: file not found: {v} (relative paths start at {Path.cwd()})")
                try:
                    out[k] = {"path": str(p), "content": self.store.file_hash(p)}
                except ValueError as e:   # a FIFO, socket or device: the message names it
                    raise RunError(f"{where}: {e}") from None
                except OSError as e:
                    raise RunError(f"{where}: cannot read {v}: {e.strerror or e}") from None
            elif kind == "out" and isinstance(v, str):
                out[k] = str(Path(v).absolute())
            else:
                out[k] = v
        return out

    def plan(self, name: str, data: dict[str, str], values=None) -> Planned:
        """Keys of ``name`` given the data hashes of its inputs (``values`` loads frame inputs)."""
        spec = self.graph.nodes[name]
        op = self.op_of(name)
        params = resolved_params(op, spec)
        canon = self._canon(op, params, name)
        for k, v in params.items():
            if path_kind(op.params[k].annotation) and isinstance(v, str):
                params[k] = str(Path(v).absolute())
        style = {s: self.graph.style.get(s, {}) for s in op.style}
        inputs = [[i.name, data.get(spec.inputs.get(i.name, ""), None)] for i in op.inputs]
        if not op.per_frame:
            for s, sec in style.items():
                for p, v in sec.items():
                    if keyframes.is_time_varying(v):
                        raise RunError(f"style.{s}.{p} cannot change over time: op '{op.name}' "
                                       f"(node '{name}') computes the whole clip at once")
            key = hash_struct(["mcflow.Node/1", *self.base(op), canon, style, inputs])
            return Planned(key, params, style, record=self.store.get_record(key))
        load = values or (lambda n: load_value(self.store, data[n]))
        frame_vals = {i.name: load(spec.inputs[i.name]) for i in op.inputs if i.kind == "frame"}
        first = next(iter(frame_vals.values()))
        whole = [x for x, i in zip(inputs, op.inputs) if i.kind != "frame"]
        base = self.base(op)
        keys, fparams = [], []
        for t in range(len(first)):
            pt = {k: keyframes.value_at(v, t) for k, v in canon.items()}
            st = keyframes.resolve(style, t)
            fh = [[k, v.frame_hash(t)] for k, v in frame_vals.items()]
            keys.append(hash_struct(["mcflow.Frame/1", *base, t, pt, st, fh, whole]))
            fparams.append(({k: keyframes.value_at(v, t) for k, v in params.items()}, st))
        key = hash_struct(["mcflow.Frames/1", keys])
        return Planned(key, params, style, keys, fparams, self.store.get_record(key))

    # ------------------------------------------------------------------ running
    def _run_once(self, names: list[str], report: Report) -> None:
        for name in names:
            t0 = time.perf_counter()
            op = self.op_of(name)
            planned = self.planned[name] = self.plan(name, self.data)
            rep = report.nodes.setdefault(name, NodeReport())
            rep.key = planned.key
            rec = planned.record
            hit = rec is not None and (not op.sink or self.outputs_intact(rec)) and self.reads_intact(rec)
            if hit:
                self._check_value(planned.record)
                self.store.touch(planned.key)
                self.data[name] = planned.record.data
                for message in (planned.record.extra or {}).get("warnings", ()):
                    warn(f"{message} (node '{name}', cached)")
                if op.per_frame and rep.status == "cached":
                    rep.frames_cached = len(planned.frame_keys)
                report.events.append(("cached", name))
            elif op.per_frame:
                self._run_frames(name, op, planned, rep, report)
            else:
                self._run_whole(name, op, planned, rep, report)
            rep.data = self.data[name]
            rep.seconds += time.perf_counter() - t0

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
        args = self._inputs(name, op)
        kwargs = dict(planned.params)
        checkpoints = Checkpoints(self.store, planned.key)
        injected = {"style": planned.style, "progress": self.progress.bind(name), "checkpoint": checkpoints,
                    "code": hash_struct(["mcflow.OpCode/1", *self.base(op)[2:]])}
        for pname, what in op.inject.items():
            kwargs[pname] = injected[what]
        with _user_errors(name, op), collect() as said, collect_reads() as read:
            out = op.fn(*args, **kwargs)
        blob = encode(out)
        refs = tuple(tuple(r) for r in out.__mcflow_refs__()) if hasattr(out, "__mcflow_refs__") else ()
        extra: dict = {}
        if said:
            extra["warnings"] = said
        if read:
            extra["reads"] = {p: self.content_of(p) for p in sorted(read)}
        if op.sink:
            outs = {}
            for k, p in op.params.items():
                if path_kind(p.annotation) == "out" and planned.params.get(k):
                    path = planned.params[k]
                    if Path(path).exists():   # an optional picture may be left out by the op
                        outs[path] = self.store.file_hash(path)
                        self.store.put_output(path, outs[path])
            extra["outputs"] = outs
        data = self.store.put_blob(blob)
        self.store.put_record(Record(planned.key, data, "value", refs, extra or None))
        checkpoints.clear()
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
        spec = self.graph.nodes[name]
        ins = tuple((i.kind, self.data[spec.inputs[i.name]]) if i.name in spec.inputs else ("none", "")
                    for i in op.inputs)
        style_param = next((p for p, w in op.inject.items() if w == "style"), None)
        tasks = [FrameTask(str(self.store.root), op.name, op.module, ins,
                           tuple((t, *planned.frame_params[t]) for t in missing[i:i + CHUNK]), style_param)
                 for i in range(0, len(missing), CHUNK)]
        executor = self.executor
        if op.gl and executor.shares_process and executor.jobs > 1:
            executor = SerialExecutor()  # one GL context per process: threads cannot share it
        bar = self.progress.bar(name, len(missing))
        try:
            with _user_errors(name, op):
                for results in executor.map(compute_frames, tasks):
                    for t, digest, size in results:
                        self.store.put_record(Record(planned.frame_keys[t], digest, "frame"))
                        digests[t], sizes[t] = digest, size
                        report.events.append(("frame", name, t))
                    bar.update(len(results))
        finally:
            bar.close()
        first_input = next(i for i in op.inputs if i.kind == "frame")
        src = load_value(self.store, self.data[spec.inputs[first_input.name]])
        info = dict(getattr(src, "info", {}) or {})
        info["frames"] = n
        out = StoredFrames(info=info, digests=tuple(digests), sizes=tuple(sizes))
        data = self.store.put_blob(encode(out))
        self.store.put_record(Record(planned.key, data, "frames", tuple(out.__mcflow_refs__())))
        self.data[name] = data
        rep.frames_computed += len(missing)
        rep.frames_cached = n - rep.frames_computed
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



@contextlib.contextmanager
def _user_errors(name: str, op: Op):
    """An op's ValueError/OSError becomes a :class:`RunError` naming the node: ops raise those
    for bad input, by convention.  Cache damage passes through, to be recomputed."""
    try:
        yield
    except CorruptEntry:
        raise
    except (ValueError, OSError) as e:
        raise RunError(f"node '{name}' ({op.name}): {e}") from e
