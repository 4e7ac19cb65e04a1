"""Checking param values from YAML against an op's annotations.

Numbers: NaN and infinities are never a param value; an integral float (``1e3`` in YAML) is
accepted for an ``int`` and becomes that int (so it hashes like ``1000``); an int is accepted for
a ``float`` and becomes a float. ``Annotated[int, Range(lo, hi)]`` bounds a number; an ``int``
declared without a Range is still bounded by :data:`DEFAULT_INT` (ints reach C code, OpenCV and
GL, as 32-bit values).
"""

from __future__ import annotations

import math
import types
import typing
from typing import Any

from dataclasses import dataclass

from .node import File, OutPath


def _num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e15 else f"{x:g}"


@dataclass(frozen=True)
class Range:
    """Annotation metadata: ``Annotated[float, Range(0, 1)]`` bounds a number (inclusive)."""

    lo: float | None = None
    hi: float | None = None

    def ok(self, v: Any) -> bool:
        return (self.lo is None or v >= self.lo) and (self.hi is None or v <= self.hi)

    def __str__(self) -> str:
        lo = "-inf" if self.lo is None else _num(self.lo)
        hi = "inf" if self.hi is None else _num(self.hi)
        return f"in [{lo}, {hi}]"


INT_LIMIT = 2**31 - 1
DEFAULT_INT = Range(-INT_LIMIT, INT_LIMIT)


def is_finite(v: Any) -> bool:
    """A number (not a bool) that is neither NaN nor infinite (an int too large for a float is not)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    try:
        return math.isfinite(v)
    except OverflowError:
        return False


def _whole(v: Any) -> bool:
    return is_finite(v) and (isinstance(v, int) or float(v).is_integer())


def with_default_range(ann: Any) -> Any:
    """``ann`` with :data:`DEFAULT_INT` made explicit on a bare top-level ``int`` (for messages)."""
    if ann is int:
        return typing.Annotated[int, DEFAULT_INT]
    if typing.get_origin(ann) in (typing.Union, types.UnionType):
        return typing.Union[tuple(with_default_range(a) for a in typing.get_args(ann))]
    return ann


def type_name(ann: Any) -> str:
    """A short human name for an annotation: ``float``, ``list[int]``, ``'a' | 'b'``, ..."""
    if ann is Any:
        return "any value"
    if typing.get_origin(ann) is typing.Annotated:
        base, *meta = typing.get_args(ann)
        return " ".join([type_name(base)] + [str(m) for m in meta if isinstance(m, Range)])
    if ann in (File, OutPath):
        return "path"
    if ann is type(None):
        return "null"
    origin = typing.get_origin(ann)
    args = typing.get_args(ann)
    if origin is typing.Literal:
        return " | ".join(repr(a) for a in args)
    if origin in (typing.Union, types.UnionType):
        return " | ".join(type_name(a) for a in args)
    if origin in (list, tuple, dict):
        return f"{origin.__name__}[{', '.join(type_name(a) for a in args if a is not Ellipsis)}]"
    return getattr(ann, "__name__", str(ann))


def check_value(value: Any, ann: Any) -> bool:
    """True if a YAML-loaded ``value`` fits ``ann`` (an int is accepted for a float)."""
    if ann is Any:
        return True
    if typing.get_origin(ann) is typing.Annotated:
        base, *meta = typing.get_args(ann)
        ranges = [m for m in meta if isinstance(m, Range)]
        if base is int and ranges:   # the declared Range replaces DEFAULT_INT
            return _whole(value) and all(m.ok(value) for m in ranges)
        return check_value(value, base) and all(m.ok(value) for m in ranges)
    if ann in (File, OutPath):   # a NUL byte cannot be in a path
        return isinstance(value, str) and "\x00" not in value
    if ann is str:
        return isinstance(value, str)
    if ann is bool:
        return isinstance(value, bool)
    if ann is int:
        return _whole(value) and DEFAULT_INT.ok(value)
    if ann is float:
        return is_finite(value)
    if ann is type(None) or ann is None:
        return value is None
    origin = typing.get_origin(ann)
    args = typing.get_args(ann)
    if origin is typing.Literal:
        return value in args
    if origin in (typing.Union, types.UnionType):
        return any(check_value(value, a) for a in args)
    if origin is list:
        return isinstance(value, list) and (not args or all(check_value(v, args[0]) for v in value))
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            return False
        if len(args) == 2 and args[1] is Ellipsis:
            return all(check_value(v, args[0]) for v in value)
        return len(value) == len(args) and all(check_value(v, a) for v, a in zip(value, args))
    if origin is dict:
        if not isinstance(value, dict):
            return False
        if not args:
            return True
        return all(check_value(k, args[0]) and check_value(v, args[1]) for k, v in value.items())
    if ann in (list, dict, tuple):
        return isinstance(value, (list, tuple) if ann is tuple else ann)
    return isinstance(value, ann) if isinstance(ann, type) else True


def coerce(value: Any, ann: Any) -> Any:
    """Normalise a checked value: ints become floats where a float is declared, integral floats
    ints where an int is (``1e3`` -> ``1000``)."""
    if typing.get_origin(ann) is typing.Annotated:
        return coerce(value, typing.get_args(ann)[0])
    if ann is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if ann is int and isinstance(value, float) and _whole(value):
        return int(value)
    origin = typing.get_origin(ann)
    args = typing.get_args(ann)
    if origin is list and args and isinstance(value, list):
        return [coerce(v, args[0]) for v in value]
    if origin is tuple and isinstance(value, (list, tuple)):
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(coerce(v, args[0]) for v in value)
        return tuple(coerce(v, a) for v, a in zip(value, args))
    if origin in (typing.Union, types.UnionType):
        for a in args:
            if a is not type(None) and check_value(value, a):
                return coerce(value, a)
    return value


def path_kind(ann: Any) -> str | None:
    """``"file"`` if ``ann`` is ``File`` (or a union holding it), ``"out"`` for ``OutPath``, else None."""
    if ann is File:
        return "file"
    if ann is OutPath:
        return "out"
    if typing.get_origin(ann) in (typing.Union, types.UnionType, typing.Annotated):
        for a in typing.get_args(ann):
            k = path_kind(a)
            if k:
                return k
    return None
