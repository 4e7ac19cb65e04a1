"""What mcflow tells the user besides its results: one-line warnings on stderr.

Any layer may call :func:`warn` (it imports nothing of mcflow).  The engine wraps each node's
computation in :func:`collect`, stores the warnings with the node's result and says them again
when the result is reused from the cache, so a cached rerun never hides a problem.
"""

from __future__ import annotations

import contextlib
import contextvars
import sys
from typing import Iterator

_COLLECTORS: contextvars.ContextVar[tuple[list[str], ...]] = contextvars.ContextVar("mcflow_log", default=())


def warn(message: str) -> None:
    """Print ``mcflow: warning: MESSAGE`` to stderr and hand it to every active collector."""
    print(f"mcflow: warning: {message}", file=sys.stderr, flush=True)
    for sink in _COLLECTORS.get():
        sink.append(message)


@contextlib.contextmanager
def collect() -> Iterator[list[str]]:
    """Within the block, every :func:`warn` is also appended to the yielded list."""
    sink: list[str] = []
    token = _COLLECTORS.set(_COLLECTORS.get() + (sink,))
    try:
        yield sink
    finally:
        _COLLECTORS.reset(token)
