"""Canonical, content-based hashing of structured values.

``hash_struct(value)`` feeds a canonical byte encoding of ``value`` into
XXH3-128 and returns the hex digest.  The encoding is type-tagged, so ``1``,
``1.0``, ``"1"`` and ``True`` hash differently, dict order does not matter, and
numpy arrays are hashed by dtype, shape and raw C-order bytes without copies
where the array is already contiguous.  Digests are stable across processes,
platforms and Python versions (pinned by tests); changing this encoding
invalidates every cache, so bump ``ENCODING`` if you ever must.
"""

from __future__ import annotations

import dataclasses
import math
import os
import struct
from pathlib import Path
from typing import Any

import xxhash

ENCODING = b"mcflow.hash/1"
_CHUNK = 1 << 24  # 16 MiB: keeps file hashing memory flat


def _new() -> "xxhash.xxh3_128":
    h = xxhash.xxh3_128()
    h.update(ENCODING)
    return h


def hash_bytes(data: bytes | memoryview) -> str:
    """Hex XXH3-128 digest of raw bytes (no type tag): the store's content checksum."""
    return xxhash.xxh3_128_hexdigest(data)


def hash_file(path: str | os.PathLike) -> str:
    """Hex XXH3-128 digest of a file's bytes, streamed in chunks."""
    h = xxhash.xxh3_128()
    with open(path, "rb") as f:
        while chunk := f.read(_CHUNK):
            h.update(chunk)
    return h.hexdigest()


def hash_path(path: str | os.PathLike, file_hash=hash_file) -> str:
    """Content hash of a file, or of a folder (its visible files' names and contents, sorted).

    ``file_hash`` hashes one file (the store passes its memoised version).
    """
    p = Path(path)
    if not p.is_dir():
        return file_hash(p)
    entries = sorted(q for q in p.iterdir() if q.is_file() and not q.name.startswith("."))
    return hash_struct(["mcflow.Dir/1", [[q.name, file_hash(q)] for q in entries]])


def hash_struct(value: Any) -> str:
    """Hash a structured value canonically.

    Parameters
    ----------
    value
        ``None``, bool, int, float, str, bytes, list/tuple, dict (str keys),
        set/frozenset, numpy arrays and scalars, frozen dataclasses and
        ``pathlib.Path`` (hashed as its string; hash file *contents* with
        :func:`hash_file`).  Objects may provide ``__mcflow_hash__()`` returning
        a hashable structure.

    Returns
    -------
    str
        32 hex characters.
    """
    h = _new()
    _feed(h, value)
    return h.hexdigest()


def _tag(h, tag: bytes, n: int | None = None) -> None:
    h.update(tag)
    if n is not None:
        h.update(struct.pack("<Q", n))


def _feed(h, v: Any) -> None:  # noqa: C901 - one flat dispatch reads best here
    if v is None:
        _tag(h, b"N")
    elif v is True or v is False:
        _tag(h, b"T" if v else b"F")
    elif isinstance(v, int):
        s = str(v).encode()
        _tag(h, b"I", len(s))
        h.update(s)
    elif isinstance(v, float):
        if math.isnan(v):
            v = math.nan  # one NaN, whatever its payload
        _tag(h, b"D")
        h.update(struct.pack("<d", v if v != 0.0 else 0.0))
    elif isinstance(v, str):
        b = v.encode("utf-8")
        _tag(h, b"S", len(b))
        h.update(b)
    elif isinstance(v, (bytes, bytearray, memoryview)):
        b = bytes(v)
        _tag(h, b"B", len(b))
        h.update(b)
    elif isinstance(v, (list, tuple)):
        _tag(h, b"L", len(v))
        for x in v:
            _feed(h, x)
    elif isinstance(v, dict):
        _tag(h, b"M", len(v))
        for k in sorted(v, key=_key_order):
            _feed(h, k)
            _feed(h, v[k])
    elif isinstance(v, (set, frozenset)):
        items = sorted((hash_struct(x) for x in v))
        _tag(h, b"E", len(items))
        for x in items:
            h.update(x.encode())
    elif isinstance(v, Path):
        _tag(h, b"P")
        _feed(h, str(v))
    elif hasattr(v, "__mcflow_hash__"):
        _tag(h, b"O")
        _feed(h, type(v).__qualname__)
        _feed(h, v.__mcflow_hash__())
    elif dataclasses.is_dataclass(v) and not isinstance(v, type):
        _tag(h, b"C")
        _feed(h, f"{type(v).__module__}.{type(v).__qualname__}")
        _feed(h, {f.name: getattr(v, f.name) for f in dataclasses.fields(v)})
    elif type(v).__module__ == "numpy":
        _feed_numpy(h, v)
    else:
        raise TypeError(f"cannot hash a value of type {type(v).__name__}: {v!r:.80}")


def _key_order(k: Any) -> tuple[str, str]:
    return (type(k).__name__, str(k))


def _feed_numpy(h, v: Any) -> None:
    import numpy as np

    if isinstance(v, np.generic):
        v = np.asarray(v)
    if not isinstance(v, np.ndarray):
        raise TypeError(f"cannot hash a numpy value of type {type(v).__name__}")
    if v.dtype.hasobject:
        raise TypeError("cannot hash a numpy array of Python objects")
    dt = v.dtype.newbyteorder("<") if v.dtype.byteorder == ">" else v.dtype
    descr = dt.str.encode()
    _tag(h, b"A", len(descr))
    h.update(descr)
    h.update(struct.pack("<Q", v.ndim))
    for n in v.shape:
        h.update(struct.pack("<Q", n))
    arr = np.ascontiguousarray(v, dtype=dt)
    h.update(arr.reshape(-1).view(np.uint8).data)
