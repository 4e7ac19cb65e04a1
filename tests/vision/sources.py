"""Test helpers shared by the vision tests: frame sources and a progress recorder."""

from __future__ import annotations


class Source:
    """A frame source (``len`` + ``get``) over a synthetic scene, a video reader or a list of
    frames; ``calls`` counts the frames read (a streaming pass reads each once)."""

    def __init__(self, frames, n: int | None = None):
        self._get = frames.frame if hasattr(frames, "frame") else frames.__getitem__
        self._n = len(frames) if n is None else n
        self.calls = 0

    def __len__(self) -> int:
        return self._n

    def get(self, t: int):
        self.calls += 1
        return self._get(t)


class Progress:
    """A ``progress(total) -> bar`` factory that records totals, updates and closes."""

    def __init__(self):
        self.totals: list[int] = []
        self.ticks: list = []

    def __call__(self, total: int):
        self.totals.append(total)
        return self

    def update(self, n: int) -> None:
        self.ticks.append(n)

    def close(self) -> None:
        self.ticks.append("closed")
