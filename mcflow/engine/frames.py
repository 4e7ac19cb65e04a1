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
_SPARSE_MAGIC = b"MCFR2"
_SPARSE_HEAD = struct.Struct("<IIBIIII")  # height, width, channels, then the box: top, left, rows, cols


def _box(a):
    """(top, left, rows, cols) of the pixels of an RGBA frame that are not all zero."""
    import numpy as np

    lit = np.ascontiguousarray(a).view(np.uint32)[..., 0] != 0
    rows = np.flatnonzero(lit.any(axis=1))
    if rows.size == 0:
        return 0, 0, 0, 0
    cols = np.flatnonzero(lit[rows[0]:rows[-1] + 1].any(axis=0))
    return int(rows[0]), int(cols[0]), int(rows[-1] - rows[0] + 1), int(cols[-1] - cols[0] + 1)


def encode_frame(image) -> bytes:
    """(H, W, 3|4) uint8 RGB(A), or (H, W) gray -> bytes: a small header, then the pixels deflated
    (zlib level 1: lossless and fast).

    An RGBA frame (a cue layer: premultiplied, mostly empty) keeps only the box round its pixels
    that are not all zero: at 1280x720 with a few streaks that is 2 ms to store instead of 7, and
    the blob is a fraction of the size. Both forms decode with :func:`decode_frame`.
    """
    import numpy as np

    a = np.asarray(image)
    if a.dtype != np.uint8:
        raise TypeError(f"a frame must be uint8, got {a.dtype}")
    if not (a.ndim == 2 or (a.ndim == 3 and a.shape[2] in (3, 4))):
        raise ValueError(f"a frame must be (H, W), (H, W, 3) or (H, W, 4), got {a.shape}")
    if a.ndim == 3 and a.shape[2] == 4:
        top, left, rows, cols = _box(a)
        crop = np.ascontiguousarray(a[top:top + rows, left:left + cols])
        head = _SPARSE_HEAD.pack(a.shape[0], a.shape[1], 4, top, left, rows, cols)
        return _SPARSE_MAGIC + head + zlib.compress(crop.tobytes(), 1)
    channels = 1 if a.ndim == 2 else a.shape[2]
    head = _FRAME_HEAD.pack(a.shape[0], a.shape[1], channels)
    return _FRAME_MAGIC + head + zlib.compress(np.ascontiguousarray(a).tobytes(), 1)


def _inflate(data, start: int, size: int) -> bytes:
    try:
        pixels = zlib.decompress(data[start:])
    except zlib.error as e:
        raise ValueError(f"a stored frame is damaged: {e}") from None
    if len(pixels) != size:
        raise ValueError("a stored frame is damaged: wrong size")
    return pixels


def decode_frame(data: bytes):
    """Bytes of :func:`encode_frame` -> the (H, W, 3|4) uint8 RGB(A) (or (H, W) gray) frame."""
    import numpy as np

    magic = data[:len(_FRAME_MAGIC)]
    if magic == _SPARSE_MAGIC and len(data) >= len(magic) + _SPARSE_HEAD.size:
        h, w, c, top, left, rows, cols = _SPARSE_HEAD.unpack(data[len(magic):len(magic) + _SPARSE_HEAD.size])
        if c != 4 or top + rows > h or left + cols > w:
            raise ValueError("a stored frame is damaged: bad box")
        pixels = _inflate(data, len(magic) + _SPARSE_HEAD.size, rows * cols * 4)
        out = np.zeros((h, w, 4), np.uint8)
        out[top:top + rows, left:left + cols] = np.frombuffer(pixels, np.uint8).reshape(rows, cols, 4)
        return out
    start = len(_FRAME_MAGIC) + _FRAME_HEAD.size
    if magic != _FRAME_MAGIC or len(data) < start:
        raise ValueError("not a stored frame")
    h, w, c = _FRAME_HEAD.unpack(data[len(_FRAME_MAGIC):start])
    a = np.frombuffer(bytearray(_inflate(data, start, h * w * c)), np.uint8)  # writable, as a decoded image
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
