"""Encode node outputs to bytes and back, without pickle.

A value is a tree of JSON types, tuples, ``Fraction``, numpy arrays and frozen
dataclasses defined inside the ``mcflow`` package.  The encoded form is::

    b"MCFV1\\n" | u64 header length | header JSON | padding to 64 | array buffers

The header holds the tree (arrays replaced by ``{"__nd__": i}``) and, per
array, its dtype, shape and byte offset.  Encoding is deterministic (sorted
keys, fixed layout), so equal values give equal bytes and therefore the same
content hash: that is what makes early cutoff work.  Decoding only ever
imports dataclasses from ``mcflow.*`` modules and only builds numeric arrays.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import struct
from fractions import Fraction
from pathlib import PurePath
from typing import Any

MAGIC = b"MCFV1\n"
_ALIGN = 64


class CodecError(ValueError):
    """A value cannot be encoded, or bytes are not a valid encoded value."""


def encode(value: Any) -> bytes:
    """Encode ``value`` to bytes (see the module docstring for the layout)."""
    arrays: list[Any] = []
    tree = _enc(value, arrays)
    metas = []
    offset = 0
    for a in arrays:
        offset = _round_up(offset)
        metas.append({"dtype": a.dtype.str, "shape": list(a.shape), "offset": offset})
        offset += a.nbytes
    header = json.dumps({"tree": tree, "arrays": metas}, sort_keys=True, separators=(",", ":"),
                        allow_nan=True).encode("utf-8")
    start = _round_up(len(MAGIC) + 8 + len(header))
    out = bytearray(start + offset)
    out[: len(MAGIC)] = MAGIC
    out[len(MAGIC): len(MAGIC) + 8] = struct.pack("<Q", len(header))
    out[len(MAGIC) + 8: len(MAGIC) + 8 + len(header)] = header
    for a, m in zip(arrays, metas):
        pos = start + m["offset"]
        out[pos: pos + a.nbytes] = a.reshape(-1).view("u1").data
    return bytes(out)


def decode(data: bytes | memoryview) -> Any:
    """Decode bytes made by :func:`encode`.  Arrays are read-only views of ``data``."""
    mv = memoryview(data)
    if bytes(mv[: len(MAGIC)]) != MAGIC:
        raise CodecError("not an mcflow value (bad magic)")
    (hlen,) = struct.unpack("<Q", mv[len(MAGIC): len(MAGIC) + 8])
    try:
        header = json.loads(bytes(mv[len(MAGIC) + 8: len(MAGIC) + 8 + hlen]))
    except ValueError as e:
        raise CodecError(f"bad header: {e}") from None
    start = _round_up(len(MAGIC) + 8 + hlen)
    arrays = []
    if header["arrays"]:
        import numpy as np  # only values holding arrays need it (keeps no-op runs light)
    for m in header["arrays"]:
        dt = np.dtype(m["dtype"])
        if dt.hasobject:
            raise CodecError("object arrays are not allowed")
        count = int(np.prod(m["shape"], dtype=np.int64))
        a = np.frombuffer(mv, dtype=dt, count=count, offset=start + m["offset"]).reshape(m["shape"])
        arrays.append(a)
    return _dec(header["tree"], arrays)


def _round_up(n: int) -> int:
    return (n + _ALIGN - 1) // _ALIGN * _ALIGN


def _enc(v: Any, arrays: list) -> Any:  # noqa: C901 - flat dispatch
    if v is None or isinstance(v, (bool, str)):
        return v
    if isinstance(v, int):
        return int(v)
    if isinstance(v, float):
        return float(v)
    if isinstance(v, Fraction):
        return {"__frac__": f"{v.numerator}/{v.denominator}"}
    if isinstance(v, PurePath):
        return str(v)
    if isinstance(v, list):
        return [_enc(x, arrays) for x in v]
    if isinstance(v, tuple):
        return {"__tuple__": [_enc(x, arrays) for x in v]}
    if isinstance(v, dict):
        if all(isinstance(k, str) and not k.startswith("__") for k in v):
            return {k: _enc(x, arrays) for k, x in v.items()}
        items = sorted(v.items(), key=lambda kv: (type(kv[0]).__name__, str(kv[0])))
        return {"__dict__": [[_enc(k, arrays), _enc(x, arrays)] for k, x in items]}
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        cls = type(v)
        if not cls.__module__.startswith("mcflow."):
            raise CodecError(f"only mcflow dataclasses can be stored, not {cls.__module__}.{cls.__qualname__}")
        fields = {f.name: _enc(getattr(v, f.name), arrays) for f in dataclasses.fields(v)}
        return {"__dc__": f"{cls.__module__}:{cls.__qualname__}", "fields": fields}
    if type(v).__module__ == "numpy":
        import numpy as np

        if isinstance(v, np.generic):
            return _enc(v.item(), arrays)
        if isinstance(v, np.ndarray):
            if v.dtype.hasobject:
                raise CodecError("object arrays cannot be stored")
            arrays.append(np.ascontiguousarray(v))
            return {"__nd__": len(arrays) - 1}
    raise CodecError(f"cannot store a value of type {type(v).__name__}")


def _dec(v: Any, arrays: list) -> Any:
    if isinstance(v, list):
        return [_dec(x, arrays) for x in v]
    if not isinstance(v, dict):
        return v
    if "__nd__" in v:
        return arrays[v["__nd__"]]
    if "__tuple__" in v:
        return tuple(_dec(x, arrays) for x in v["__tuple__"])
    if "__frac__" in v:
        return Fraction(v["__frac__"])
    if "__dict__" in v:
        return {_hashable(_dec(k, arrays)): _dec(x, arrays) for k, x in v["__dict__"]}
    if "__dc__" in v:
        cls = _dataclass(v["__dc__"])
        return cls(**{k: _dec(x, arrays) for k, x in v["fields"].items()})
    return {k: _dec(x, arrays) for k, x in v.items()}


def _hashable(k: Any) -> Any:
    return tuple(k) if isinstance(k, list) else k


def _dataclass(ref: str) -> type:
    module, _, qualname = ref.partition(":")
    if not module.startswith("mcflow."):
        raise CodecError(f"refusing to load {ref}: not an mcflow type")
    obj: Any = importlib.import_module(module)
    for part in qualname.split("."):
        obj = getattr(obj, part)
    if not (isinstance(obj, type) and dataclasses.is_dataclass(obj)):
        raise CodecError(f"{ref} is not a dataclass")
    return obj
