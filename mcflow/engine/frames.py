"""Frame sequences inside the engine: per-frame op outputs kept in the store.

A per-frame op's output is a :class:`StoredFrames`: the sequence's info and
one content digest per frame (a blob of the pixels compressed losslessly with
zstd, a cue layer as the box of its non-empty pixels; see :func:`encode_frame`).
It reads frames from the *active* store, set by whoever runs the graph, so the
value itself (and therefore its hash) does not depend on where the cache lives.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass
from typing import Any

from ..blobs import active_store, read_blob, set_active_store
from ..op import Frames

__all__ = ["StoredFrames", "active_store", "decode_frame", "encode_frame", "set_active_store"]


_FRAME_MAGIC = b"MCFR1"   # zlib (the first format: still read)
_FRAME_HEAD = struct.Struct("<IIB")  # height, width, channels
_FULL_MAGIC = b"MCFR3"    # the frame, zstd
_SPARSE_MAGIC = b"MCFR2"  # the box of an RGBA frame's pixels that are not all zero, zstd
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


def _compressor():
    import zstandard

    return zstandard.ZstdCompressor(level=1)   # one per call: a zstd context is not thread-safe


def encode_frame(image) -> bytes:
    """(H, W, 3|4) uint8 RGB(A), or (H, W) gray -> bytes: a small header, then the pixels compressed
    with zstd at level 1 (lossless).

    Measured on a composited 1280x720 frame: 5.7 ms to 30 % of its size and 2.2 ms back, where
    zlib's fastest level takes 26.5 ms to the same size and 8.1 ms back, and PNG 46 ms. An RGBA
    frame (a cue layer: premultiplied, mostly empty) keeps only the box round its pixels that are
    not all zero. Every form decodes with :func:`decode_frame`.
    """
    import numpy as np

    a = np.asarray(image)
    if a.dtype != np.uint8:
        raise TypeError(f"a frame must be uint8, got {a.dtype}")
    if not (a.ndim == 2 or (a.ndim == 3 and a.shape[2] in (3, 4))):
        raise ValueError(f"a frame must be (H, W), (H, W, 3) or (H, W, 4), got {a.shape}")
    pack = _compressor()
    if a.ndim == 3 and a.shape[2] == 4:
        top, left, rows, cols = _box(a)
        crop = np.ascontiguousarray(a[top:top + rows, left:left + cols])
        head = _SPARSE_HEAD.pack(a.shape[0], a.shape[1], 4, top, left, rows, cols)
        return _SPARSE_MAGIC + head + pack.compress(crop.tobytes())
    channels = 1 if a.ndim == 2 else a.shape[2]
    head = _FRAME_HEAD.pack(a.shape[0], a.shape[1], channels)
    return _FULL_MAGIC + head + pack.compress(np.ascontiguousarray(a).tobytes())


def _unpack(data, start: int, size: int, zstd: bool) -> bytes:
    import zstandard

    try:
        pixels = (zstandard.ZstdDecompressor().decompress(data[start:], max_output_size=size) if zstd
                  else zlib.decompress(data[start:]))
    except (zlib.error, zstandard.ZstdError) as e:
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
        out = np.zeros((h, w, 4), np.uint8)
        if rows and cols:
            pixels = _unpack(data, len(magic) + _SPARSE_HEAD.size, rows * cols * 4, True)
            out[top:top + rows, left:left + cols] = np.frombuffer(pixels, np.uint8).reshape(rows, cols, 4)
        return out
    start = len(_FRAME_MAGIC) + _FRAME_HEAD.size
    if magic not in (_FRAME_MAGIC, _FULL_MAGIC) or len(data) < start:
        raise ValueError("not a stored frame")
    h, w, c = _FRAME_HEAD.unpack(data[len(_FRAME_MAGIC):start])
    pixels = _unpack(data, start, h * w * c, magic == _FULL_MAGIC)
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
