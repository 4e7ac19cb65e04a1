"""The op contract: what a function declares to become a graph op, and how param values are checked.

Nothing here imports the rest of mcflow: the ops (``mcflow.nodes``), the engine and the graph builder
all stand on it.

**Ops.** ``@node`` makes a plain function an op. Positional parameters are *inputs* (wired by
``inputs:`` in a graph), keyword-only ones *params* (from ``params:``, a style or ``--set``). A
per-frame op takes the frame index ``t`` first and is called once per output frame. Annotations say
what the engine does with a parameter: ``Frame`` (per-frame ops: frame ``t`` of a frames input, its
key depending on that frame alone; ``FrameSize``: only its (height, width), not decoded), ``Frames`` (a whole sequence, streamed), a :class:`Kind` (the
kind of value a wire carries, checked at load), ``File`` (an input path hashed by content),
``OutPath`` (an output path: the op is a *sink*, rerun when its file is gone or changed); and,
injected by the engine and never hashed, ``Progress`` (``progress(total, desc)`` -> a bar),
``Style`` (the op's style sections, resolved at ``t`` for per-frame ops), ``Checkpoint``
(``get``/``put`` of finished parts, so a killed whole-clip op resumes) and ``Code`` (the op's code
identity, for values that name their code later, like a source's frame hashes).

**Param values.** NaN and infinities are never a param value; an integral float (``1e3`` in YAML)
is accepted for an ``int`` and becomes that int (so it hashes like ``1000``); an int is accepted for
a ``float`` and becomes a float. ``Annotated[int, Range(lo, hi)]`` bounds a number; an ``int``
declared without a Range is still bounded by :data:`DEFAULT_INT` (ints reach C code, OpenCV and GL,
as 32-bit values).
"""

from __future__ import annotations

import inspect
import math
import types
import typing
from dataclasses import dataclass, field
from typing import Any, Callable

_MISSING = inspect.Parameter.empty


class File(str):
    """Annotation: an input file or folder path, hashed by content."""


class OutPath(str):
    """Annotation: an output file or folder path written by a sink op."""


class Kind:
    """Base of the kinds of value that flow on a graph's wires.

    An op says what it gives with its return annotation (``-> Tracks``) and what each input takes
    with the input's annotation (``track: Tracks``); loading a graph checks every wire against both
    (a subclass is accepted where its base is taken). A per-frame op gives :class:`Frames`. Inputs
    or returns annotated otherwise (or not at all) are not checked.
    """

    label: str = ""  # a short name for messages ("tracks"); the class name lowercased by default

    @classmethod
    def describe(cls) -> str:  # a name for messages
        return cls.label or cls.__name__.lower()


class Frames(Kind):
    """A frame sequence: ``len(frames)``, ``frames.get(t)`` (an (H, W, C) uint8 array),
    ``frames.frame_hash(t)`` (the identity of frame ``t``), ``frames.info`` (width, height, fps,
    ...); iterating yields every frame in order. As an input annotation: the whole sequence,
    streamed by the op. Sources subclass it and implement ``__len__``, ``get`` and ``frame_hash``."""

    label = "frames"

    def __iter__(self):
        for t in range(len(self)):
            yield self.get(t)

    def size(self, t: int) -> tuple[int, int]:  # (height, width); sources knowing it undecoded override it
        return tuple(self.get(t).shape[:2])


class Frame:
    """Annotation: one frame of a :class:`Frames` input (per-frame ops only)."""


class FrameSize:
    """Annotation: only the (height, width) of frame ``t`` (not decoded; keyed as a ``Frame``)."""


def gives(op: "Op") -> type | None:
    """The kind an op's output is (:class:`Frames` for a per-frame op), or None when undeclared."""
    return Frames if op.per_frame else op.output


def takes(i: "Input") -> type | None:
    """The kind an input takes, or None when undeclared."""
    return Frames if i.kind in ("frame", "frames") else i.takes


def wire_error(i: "Input", op: "Op") -> tuple[str, str] | None:
    """(what input ``i`` takes, what ``op`` gives) when ``op``'s output cannot feed ``i``; None when
    it can (or either side does not say)."""
    want, have = takes(i), gives(op)
    if want is None or have is None or issubclass(have, want):
        return None
    return want.describe(), have.describe()


class Progress:
    """Annotation: the engine injects a progress-bar factory here."""


class Style:
    """Annotation: the engine injects the op's style sections here."""


class Checkpoint:
    """Annotation: the engine injects partial results (``get``/``put(name)``, ``put_blob``) to resume; ``map`` runs parts in workers."""


class Code(str):
    """Annotation: the engine injects the op's code identity here (see the module docstring)."""


@dataclass(frozen=True)
class Input:
    name: str
    kind: str  # "frame" | "frames" | "value"
    optional: bool = False
    size_only: bool = False  # a "frame" input annotated FrameSize
    takes: type | None = None  # a Kind subclass, for a "value" input that declares one


@dataclass(frozen=True)
class Param:
    name: str
    annotation: Any
    default: Any = _MISSING

    @property
    def required(self) -> bool:
        return self.default is _MISSING


@dataclass(frozen=True)
class Op:
    """A registered op: its function plus what the engine needs to know about it."""

    name: str
    fn: Callable[..., Any]
    inputs: tuple[Input, ...]
    params: dict[str, Param]
    per_frame: bool = False
    style: dict[str, dict[str, Any]] = field(default_factory=dict)
    gl: bool = False
    files: Callable[[], list] | None = None
    output: type | None = None  # the Kind it gives (whole-clip ops that declare one)
    version: int = 1
    inject: dict[str, str] = field(default_factory=dict)  # param -> "progress" | "style" | "checkpoint" | "code"

    @property
    def module(self) -> str:
        return self.fn.__module__

    @property
    def sink(self) -> bool:
        return any(path_kind(p.annotation) == "out" for p in self.params.values())

    @property
    def summary(self) -> str:
        doc = inspect.getdoc(self.fn) or ""
        return doc.splitlines()[0] if doc else ""


REGISTRY: dict[str, Op] = {}


def node(name: str | None = None, *, per_frame: bool = False, style: dict | None = None, gl: bool = False,
         files: Callable[[], list] | None = None, version: int = 1) -> Callable:
    """Register a function as an op named ``name`` (default: the function's name).

    ``per_frame``: called per output frame as ``fn(t, *inputs, **params)``. ``style``: ``{section:
    {param: default}}``, the style schema it reads. ``gl``: it draws with OpenGL (one context per
    process, so its frames are never computed by threads sharing one). ``files``: returns the paths
    of files beyond Python modules whose bytes are part of its code (shader programs and what they
    include), called when a key is made. ``version``: bump to invalidate results when something the
    source hash cannot see changed.
    """

    def wrap(fn: Callable) -> Callable:
        op = _make_op(name or fn.__name__, fn, per_frame, style or {}, gl, files, version)
        if op.name in REGISTRY and REGISTRY[op.name].fn.__qualname__ != fn.__qualname__:
            raise ValueError(f"op {op.name!r} is defined twice")
        REGISTRY[op.name] = op
        fn.__mcflow_op__ = op
        return fn

    return wrap


def _make_op(name, fn, per_frame, style, gl, files, version) -> Op:
    sig = inspect.signature(fn)
    hints = typing.get_type_hints(fn, include_extras=True)
    inputs: list[Input] = []
    params: dict[str, Param] = {}
    inject: dict[str, str] = {}
    positional = [p for p in sig.parameters.values()
                  if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    if per_frame:
        if not positional or positional[0].name != "t":
            raise TypeError(f"per-frame op {name!r} must take the frame index `t` first")
        positional = positional[1:]
    for p in positional:
        ann = hints.get(p.name)
        kind = "frame" if ann in (Frame, FrameSize) else "frames" if ann is Frames else "value"
        if kind == "frame" and not per_frame:
            raise TypeError(f"op {name!r}: `Frame` inputs need per_frame=True (use `Frames`)")
        inputs.append(Input(p.name, kind, optional=p.default is not _MISSING, takes=_kind_of(ann),
                            size_only=ann is FrameSize))
    for p in sig.parameters.values():
        if p.kind is not p.KEYWORD_ONLY:
            continue
        ann = hints.get(p.name, Any)
        if ann is Progress:
            inject[p.name] = "progress"
        elif ann is Style:
            inject[p.name] = "style"
        elif ann is Checkpoint:
            inject[p.name] = "checkpoint"
        elif ann is Code:
            if per_frame:
                raise TypeError(f"per-frame op {name!r} cannot take `Code` (a whole-clip op's frames name it)")
            inject[p.name] = "code"
        else:
            params[p.name] = Param(p.name, ann, p.default)
    if style and "style" not in inject.values():
        raise TypeError(f"op {name!r} declares style sections but has no `*, style: Style` param")
    return Op(name=name, fn=fn, inputs=tuple(inputs), params=params, per_frame=per_frame,
              style=style, gl=gl, files=files, output=_kind_of(hints.get("return")), version=version,
              inject=inject)


def _kind_of(ann: Any) -> type | None:
    return ann if isinstance(ann, type) and issubclass(ann, Kind) else None


# ----------------------------------------------------------------------------- param values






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
