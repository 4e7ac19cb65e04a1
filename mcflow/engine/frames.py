"""Frame sequences inside the engine: per-frame op outputs kept in the store.

A per-frame op's output is a :class:`StoredFrames`: the sequence's info and
one content digest per frame (a PNG blob, lossless and compact).  It reads
frames from the *active* store, set by whoever runs the graph, so the value
itself (and therefore its hash) does not depend on where the cache lives.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

_ACTIVE: list = []


def set_active_store(store) -> None:
    """Make ``store`` the one :class:`StoredFrames` read from in this process."""
    _ACTIVE[:] = [store]


def active_store():
    if not _ACTIVE:
        raise RuntimeError("no active mcflow store in this process")
    return _ACTIVE[0]


def encode_frame(image) -> bytes:
    """(H, W, 3|4) uint8 RGB(A), or (H, W) gray -> PNG bytes (fast compression)."""
    import cv2
    import numpy as np

    a = np.asarray(image)
    if a.dtype != np.uint8:
        raise TypeError(f"a frame must be uint8, got {a.dtype}")
    if a.ndim == 3 and a.shape[2] == 3:
        a = cv2.cvtColor(a, cv2.COLOR_RGB2BGR)
    elif a.ndim == 3 and a.shape[2] == 4:
        a = cv2.cvtColor(a, cv2.COLOR_RGBA2BGRA)
    elif a.ndim != 2:
        raise ValueError(f"a frame must be (H, W), (H, W, 3) or (H, W, 4), got {a.shape}")
    ok, buf = cv2.imencode(".png", a, [cv2.IMWRITE_PNG_COMPRESSION, 1])
    if not ok:
        raise RuntimeError("PNG encoding failed")
    return buf.tobytes()


def decode_frame(data: bytes):
    """PNG bytes -> (H, W, 3|4) uint8 RGB(A) (or (H, W) gray)."""
    import cv2
    import numpy as np

    a = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    if a is None:
        raise ValueError("not a PNG frame")
    if a.ndim == 3 and a.shape[2] == 3:
        return cv2.cvtColor(a, cv2.COLOR_BGR2RGB)
    if a.ndim == 3 and a.shape[2] == 4:
        return cv2.cvtColor(a, cv2.COLOR_BGRA2RGBA)
    return a


@dataclass(frozen=True)
class StoredFrames:
    """A frame sequence whose frames are blobs in the store."""

    info: dict[str, Any]
    digests: tuple[str, ...]
    sizes: tuple[int, ...]

    def __len__(self) -> int:
        return len(self.digests)

    def frame_hash(self, t: int) -> str:
        return self.digests[t]

    def get(self, t: int):
        return decode_frame(active_store().get_blob(self.digests[t]))

    def __iter__(self):
        for t in range(len(self)):
            yield self.get(t)

    def __mcflow_refs__(self) -> list[tuple[str, int]]:
        return list(zip(self.digests, self.sizes))
