"""The ``@node`` decorator: a plain function becomes a graph op.

Positional parameters are *inputs* (wired by ``inputs:`` in a graph);
keyword-only parameters are *params* (from ``params:``, a style or ``--set``).
A per-frame op takes the frame index ``t`` as its first positional parameter
and is called once per output frame.  Annotations say what the engine must
do with a parameter:

``Frame``     (per-frame ops) the input's frame ``t`` as an array; the frame key
              depends on that frame alone, not on the whole sequence.
``Frames``    a whole frame sequence (an object with ``len``, ``get(t)``,
              ``frame_hash(t)`` and ``info``), streamed by the op.
``File``      a path param hashed by content (relative to the working directory).
``OutPath``   an output path: the op is a *sink* and is rerun if the file is gone
              or changed.
``Progress``  injected by the engine: ``progress(total, desc)`` returns a bar with
              ``update(n)``; never hashed.
``Style``     injected by the engine: the style sections named in ``style=``,
              validated, and for per-frame ops resolved at frame ``t``.
``Checkpoint`` injected by the engine (whole-clip ops): ``get(name)`` / ``put(name,
              value)`` keep finished parts, so a killed run resumes; never hashed.
"""

from __future__ import annotations

import inspect
import typing
from dataclasses import dataclass, field
from typing import Any, Callable

_MISSING = inspect.Parameter.empty


class File(str):
    """Annotation: an input file or folder path, hashed by content."""


class OutPath(str):
    """Annotation: an output file or folder path written by a sink op."""


class Frame:
    """Annotation: one frame of a sequence input (per-frame ops only)."""


class Frames:
    """Annotation: a whole frame sequence input."""


class Progress:
    """Annotation: the engine injects a progress-bar factory here."""


class Style:
    """Annotation: the engine injects the op's style sections here."""


class Checkpoint:
    """Annotation: the engine injects a store of partial results (``get(name)``, ``put(name,
    value)``) so a whole-clip op killed half-way resumes from its last finished part."""


@dataclass(frozen=True)
class Input:
    name: str
    kind: str  # "frame" | "frames" | "value"
    optional: bool = False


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
    shaders: tuple[str, ...] = ()
    version: int = 1
    inject: dict[str, str] = field(default_factory=dict)  # param -> "progress" | "style" | "checkpoint"

    @property
    def module(self) -> str:
        return self.fn.__module__

    @property
    def sink(self) -> bool:
        from .types import path_kind

        return any(path_kind(p.annotation) == "out" for p in self.params.values())

    @property
    def summary(self) -> str:
        doc = inspect.getdoc(self.fn) or ""
        return doc.splitlines()[0] if doc else ""


REGISTRY: dict[str, Op] = {}


def node(name: str | None = None, *, per_frame: bool = False, style: dict | None = None,
         shaders: tuple[str, ...] | list[str] = (), version: int = 1) -> Callable:
    """Register a function as an op named ``name`` (default: the function's name).

    Parameters
    ----------
    per_frame
        The op is called per output frame as ``fn(t, *inputs, **params)``.
    style
        ``{section: {param: default}}``: the style schema this op reads.
    shaders
        Names of the shader programs (``shaders/<name>.glsl``) it uses; their
        sources are part of its key.
    version
        Bump to invalidate results when something the source hash cannot see changed.
    """

    def wrap(fn: Callable) -> Callable:
        op = _make_op(name or fn.__name__, fn, per_frame, style or {}, tuple(shaders), version)
        if op.name in REGISTRY and REGISTRY[op.name].fn.__qualname__ != fn.__qualname__:
            raise ValueError(f"op {op.name!r} is defined twice")
        REGISTRY[op.name] = op
        fn.__mcflow_op__ = op
        return fn

    return wrap


def _make_op(name, fn, per_frame, style, shaders, version) -> Op:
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
        kind = "frame" if ann is Frame else "frames" if ann is Frames else "value"
        if kind == "frame" and not per_frame:
            raise TypeError(f"op {name!r}: `Frame` inputs need per_frame=True (use `Frames`)")
        inputs.append(Input(p.name, kind, optional=p.default is not _MISSING))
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
        else:
            params[p.name] = Param(p.name, ann, p.default)
    if style and "style" not in inject.values():
        raise TypeError(f"op {name!r} declares style sections but has no `*, style: Style` param")
    return Op(name=name, fn=fn, inputs=tuple(inputs), params=params, per_frame=per_frame,
              style=style, shaders=shaders, version=version, inject=inject)


def load_ops() -> dict[str, Op]:
    """Import every module of ``mcflow.nodes`` (registering its ops) and return the registry."""
    import importlib
    import pkgutil

    import mcflow.nodes as pkg

    for info in sorted(pkgutil.iter_modules(pkg.__path__), key=lambda i: i.name):
        if not info.name.startswith("_"):
            importlib.import_module(f"{pkg.__name__}.{info.name}")
    return REGISTRY
