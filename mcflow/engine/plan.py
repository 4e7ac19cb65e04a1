"""Planning a node: its settings, its key, and per frame the key and the params and style at ``t``.

Keys are described in :mod:`mcflow.engine.run`; :class:`Planner` is what run and explain share.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .. import keyframes
from ..hashing import hash_struct
from ..op import Op, path_kind
from .code import files_hash, module_hash
from .graph import Graph, resolved_params
from .store import CorruptEntry, Record, Store
from .worker import load_value


class RunError(Exception):
    """A user error found while running (a missing input file, a failing op)."""


@dataclass
class Planned:
    """What planning found for one node (shared by run and explain)."""

    key: str
    params: dict[str, Any]
    style: dict[str, Any]
    frame_keys: list[str] | None = None
    frame_params: list[tuple[dict, dict]] | None = None
    record: Record | None = None


class Planner:
    """Keys of a graph's nodes against a store."""

    def __init__(self, graph: Graph, store: Store):
        self.graph, self.store, self.ops = graph, store, graph.ops
        self._bases: dict[str, list] = {}   # op name -> code identity, worked out once per run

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

    def settings(self, name: str) -> tuple[Op, dict, dict, dict]:
        """(op, params with absolute paths, params as keyed (files by content), style sections) of a node."""
        op = self.op_of(name)
        params = resolved_params(op, self.graph.nodes[name])
        canon = self._canon(op, params, name)
        for k, v in params.items():
            if path_kind(op.params[k].annotation) and isinstance(v, str):
                params[k] = str(Path(v).absolute())
        return op, params, canon, {s: self.graph.style.get(s, {}) for s in op.style}

    def frame_keyer(self, name: str, data: dict[str, str], settings=None):
        """``(t, frame input hashes [[input, hash], ...]) -> (key of frame t, (params at t, style at t))``
        for per-frame node ``name``, given the data hashes of its other inputs."""
        op, params, canon, style = settings or self.settings(name)
        spec = self.graph.nodes[name]
        whole = [[i.name, data.get(spec.inputs.get(i.name, ""), None)] for i in op.inputs if i.kind != "frame"]
        base = self.base(op)

        def at(t: int, fh: list) -> tuple[str, tuple[dict, dict]]:
            pt = {k: keyframes.value_at(v, t) for k, v in canon.items()}
            st = keyframes.resolve(style, t)
            return (hash_struct(["mcflow.Frame/1", *base, t, pt, st, fh, whole]),
                    ({k: keyframes.value_at(v, t) for k, v in params.items()}, st))
        return at

    def plan(self, name: str, data: dict[str, str], values=None) -> Planned:
        """Keys of ``name`` given the data hashes of its inputs (``values`` loads frame inputs)."""
        spec = self.graph.nodes[name]
        settings = op, params, canon, style = self.settings(name)
        if not op.per_frame:
            inputs = [[i.name, data.get(spec.inputs.get(i.name, ""), None)] for i in op.inputs]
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
        at = self.frame_keyer(name, data, settings)
        keys, fparams = [], []
        for t in range(len(first)):
            k, fp = at(t, [[k, v.frame_hash(t)] for k, v in frame_vals.items()])
            keys.append(k)
            fparams.append(fp)
        key = hash_struct(["mcflow.Frames/1", keys])
        return Planned(key, params, style, keys, fparams, self.store.get_record(key))


@contextlib.contextmanager
def user_errors(name: str, op: Op):
    """An op's ValueError/OSError becomes a :class:`RunError` naming the node: ops raise those
    for bad input, by convention.  Cache damage passes through, to be recomputed."""
    try:
        yield
    except CorruptEntry:
        raise
    except (ValueError, OSError) as e:
        raise RunError(f"node '{name}' ({op.name}): {e}") from e
