"""Work that may run in another process: loading values, computing frames.

Everything here takes plain, picklable data (a store root, op name, data
hashes) so the same code serves the serial, thread and process executors.
"""

from __future__ import annotations

import importlib
import threading
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

from .codec import decode
from .frames import encode_frame, set_active_store
from .node import load_ops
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
    frames: tuple[tuple[int, dict, dict], ...]
    style_param: str | None = None


def compute_frames(task: FrameTask) -> list[tuple[int, str, int]]:
    """Run a chunk of a per-frame op; store each frame; return (t, digest, size) per frame."""
    store = Store(task.root)
    set_active_store(store)
    importlib.import_module(task.module)
    op = load_ops()[task.op]
    values = [load_value(store, h) if kind != "none" else None for kind, h in task.inputs]
    out = []
    for t, params, style in task.frames:
        args = [v.get(t) if kind == "frame" else v for (kind, _), v in zip(task.inputs, values)]
        kwargs = dict(params)
        if task.style_param:
            kwargs[task.style_param] = style
        png = encode_frame(op.fn(t, *args, **kwargs))
        out.append((t, store.put_blob(png), len(png)))
    return out
