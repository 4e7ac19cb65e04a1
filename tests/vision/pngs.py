"""PNG bytes built by hand, so that a test can make exactly the PNG it needs: palette images,
and damaged files (a bad checksum, broken image data, a bad row filter, a lying header)."""

from __future__ import annotations

import struct
import zlib

import numpy as np

SIGNATURE = b"\x89PNG\r\n\x1a\n"


def chunk(kind: bytes, data: bytes, crc: int | None = None) -> bytes:
    crc = zlib.crc32(kind + data) if crc is None else crc
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc)


def header(width: int, height: int, depth: int, ctype: int) -> bytes:
    return chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, depth, ctype, 0, 0, 0))


def scanlines(a: np.ndarray, filter_byte: int = 0) -> bytes:
    """Rows of an (H, W) or (H, W, C) uint8/uint16 array, each after its filter byte (16-bit big-endian)."""
    a = np.asarray(a)
    a = a.astype(">u2") if a.dtype == np.uint16 else a.astype(np.uint8)
    rows = a.reshape(a.shape[0], -1).view(np.uint8)
    return b"".join(bytes([filter_byte]) + r.tobytes() for r in rows)


def png(a: np.ndarray, *, ctype: int | None = None, palette: np.ndarray | None = None,
        filter_byte: int = 0, idat: bytes | None = None, extra: bytes = b"") -> bytes:
    """A PNG of ``a`` (grey, RGB, RGBA or, with ``palette`` (K, 3) uint8, palette indices).

    ``idat`` replaces the compressed image data (with a correct checksum); ``extra`` is inserted
    before it (an ancillary chunk, say)."""
    a = np.asarray(a)
    depth = 16 if a.dtype == np.uint16 else 8
    if ctype is None:
        ctype = 3 if palette is not None else {2: 0, 3: {3: 2, 4: 6}.get(a.shape[-1], 0)}[a.ndim]
    out = SIGNATURE + header(a.shape[1], a.shape[0], depth, ctype)
    if palette is not None:
        out += chunk(b"PLTE", np.asarray(palette, np.uint8).tobytes())
    data = zlib.compress(scanlines(a, filter_byte)) if idat is None else idat
    return out + extra + chunk(b"IDAT", data) + chunk(b"IEND", b"")
