"""Files an op reads beyond its declared inputs (a ``meta.json`` beside a frame folder, say).

An op calls :func:`note_read` for each such file, present or not (its absence is what was read
too).  The engine collects them around the op, stores each one's content hash with the op's
result, and reuses that result only while every one of them is unchanged.  Pure: stdlib only.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
from pathlib import Path
from typing import Iterator

_COLLECTORS: contextvars.ContextVar[tuple[set[str], ...]] = contextvars.ContextVar("mcflow_reads", default=())


def note_read(path: str | os.PathLike) -> None:
    """Say that the running op's result depends on ``path`` (a file that may not exist)."""
    p = str(Path(path).absolute())
    for sink in _COLLECTORS.get():
        sink.add(p)


@contextlib.contextmanager
def collect_reads() -> Iterator[set[str]]:
    """Within the block, every :func:`note_read` path is added to the yielded set."""
    sink: set[str] = set()
    token = _COLLECTORS.set(_COLLECTORS.get() + (sink,))
    try:
        yield sink
    finally:
        _COLLECTORS.reset(token)
