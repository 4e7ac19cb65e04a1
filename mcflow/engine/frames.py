"""Frame sequences inside the engine: per-frame op outputs kept in the store.

A per-frame op's output is a :class:`StoredFrames`: the sequence's info and
one content digest per frame (a blob of the pixels deflated: lossless, no image
library needed).  It reads
frames from the *active* store, set by whoever runs the graph, so the value
itself (and therefore its hash) does not depend on where the cache lives.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass
from typing import Any

from ..blobs import active_store, read_blob, set_active_store
from ..op import Frames

__all__ = ["StoredFrames", "active_store", "decode_frame", "encode_frame", "set_active_store"]


_FRAME_MAGIC = b"MCFR1"
_FRAME_HEAD = struct.Struct("<IIB")  # height, width, channels


def encode_frame(image) -> bytes:
    """(H, W, 3|4) uint8 RGB(A), or (H, W) gray -> bytes: a small header, then the pixels deflated
    (zlib level 1: lossless, and fast on cue layers that are mostly empty)."""
    import numpy as np

    a = np.asarray(image)
    if a.dtype != np.uint8:
        raise TypeError(f"a frame must be uint8, got {a.dtype}")
    if not (a.ndim == 2 or (a.ndim == 3 and a.shape[2] in (3, 4))):
        raise ValueError(f"a frame must be (H, W), (H, W, 3) or (H, W, 4), got {a.shape}")
    channels = 1 if a.ndim == 2 else a.shape[2]
    head = _FRAME_HEAD.pack(a.shape[0], a.shape[1], channels)
    return _FRAME_MAGIC + head + zlib.compress(np.ascontiguousarray(a).tobytes(), 1)


def decode_frame(data: bytes):
    """Bytes of :func:`encode_frame` -> the (H, W, 3|4) uint8 RGB(A) (or (H, W) gray) frame."""
    import numpy as np

    start = len(_FRAME_MAGIC) + _FRAME_HEAD.size
    if data[:len(_FRAME_MAGIC)] != _FRAME_MAGIC or len(data) < start:
        raise ValueError("not a stored frame")
    h, w, c = _FRAME_HEAD.unpack(data[len(_FRAME_MAGIC):start])
    try:
        pixels = zlib.decompress(data[start:])
    except zlib.error as e:
        raise ValueError(f"a stored frame is damaged: {e}") from None
    if len(pixels) != h * w * c:
        raise ValueError("a stored frame is damaged: wrong size")
    a = np.frombuffer(bytearray(pixels), np.uint8)  # writable, as a decoded image would be
    return a.reshape((h, w) if c == 1 else (h, w, c))


@dataclass(frozen=True)
class StoredFrames(Frames):
    """A frame sequence whose frames are blobs in the store."""

    info: dict[str, Any]
    digests: tuple[str, ...]
    sizes: tuple[int, ...]

    def __len__(self) -> int:
        return len(self.digests)

    def frame_hash(self, t: int) -> str:
        return self.digests[t]

    def get(self, t: int):
        return decode_frame(read_blob(self.digests[t]))

    def __mcflow_refs__(self) -> list[tuple[str, int]]:
        return list(zip(self.digests, self.sizes))
