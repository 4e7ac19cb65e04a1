"""Load GLSL programs kept as one file per program under ``shaders/``.

A program file starts with ``#version 330 core`` and holds every stage, each
under a guard::

    #version 330 core
    #include "lib/coords.glsl"
    #if defined VERTEX_SHADER
    ...
    #elif defined FRAGMENT_SHADER
    ...
    #endif

The loader builds one source per stage present (vertex and fragment always;
geometry when the file mentions ``GEOMETRY_SHADER``) by injecting
``#define <STAGE>_SHADER`` and the caller's defines right after ``#version``,
and by splicing ``#include "path"`` (relative to the shader folder; each file
at most once per program, as if it had ``#pragma once``; depth limit
`MAX_INCLUDE_DEPTH`). ``#line`` directives keep the driver's line numbers
tied to the original files, so `ShaderError` can say ``shaders/disc.glsl:12``.
"""

from __future__ import annotations

import re
import weakref
from dataclasses import dataclass
from pathlib import Path

from typing import TYPE_CHECKING

from mcflow.resources import data_dir

if TYPE_CHECKING:   # moderngl is imported where a program is built: planning a run only hashes files
    import moderngl

MAX_INCLUDE_DEPTH = 8
STAGES = ("VERTEX_SHADER", "GEOMETRY_SHADER", "FRAGMENT_SHADER")
_STAGE_ARGS = {
    "VERTEX_SHADER": "vertex_shader",
    "GEOMETRY_SHADER": "geometry_shader",
    "FRAGMENT_SHADER": "fragment_shader",
}
_VERSION = "#version 330 core"
# Mesa (22.x) reports source-string number 0 for semantic errors even after
# ``#line N k``; only syntax errors keep k. So the file is encoded in the line
# number itself: file k's line n is emitted as k * _LINE_STRIDE + n. The main
# file is k = 0, so its numbers read naturally in raw driver logs.
_LINE_STRIDE = 10000

_INCLUDE_RE = re.compile(r'^\s*#\s*include\s+"([^"]+)"\s*(//.*)?$')
_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
# "0:12(5): error: ..." (Mesa), "0(12) : error C0000: ..." (NVIDIA), "ERROR: 0:12: ..." (AMD and others)
_LOG_RES = (
    re.compile(r"^\s*(?P<src>\d+):(?P<line>\d+)\(\d+\):\s*(?P<msg>.*)$"),
    re.compile(r"^\s*(?P<src>\d+)\((?P<line>\d+)\)\s*:\s*(?P<msg>.*)$"),
    re.compile(r"^\s*(?P<kind>ERROR|WARNING):\s*(?P<src>\d+):(?P<line>\d+):\s*(?P<msg>.*)$"),
)


class ShaderError(RuntimeError):
    """A shader could not be assembled, compiled or linked.

    The message has one line per driver diagnostic, as
    ``shaders/<file>.glsl:<line>: <driver message> (<stage>)``. ``locations``
    holds the (file label, line) pairs found, first first.
    """

    def __init__(self, message: str, locations: list[tuple[str, int]] | None = None) -> None:
        super().__init__(message)
        self.locations = locations or []


@dataclass(frozen=True)
class _Assembled:
    body: str  # everything after the #version line, with #line markers, before stage defines
    files: tuple[Path, ...]  # index = file number in the line encoding
    labels: tuple[str, ...]


def _root(root: str | Path | None) -> Path:
    return Path(root).resolve() if root is not None else data_dir("shaders").resolve()


def _label(root: Path, path: Path) -> str:
    return f"{root.name}/{path.relative_to(root).as_posix()}"


def _resolve(root: Path, rel: str, where: str) -> Path:
    path = (root / rel).resolve()
    if not path.is_relative_to(root):
        raise ShaderError(f"{where}: include {rel!r} points outside the shader folder {root}")
    if not path.is_file():
        raise ShaderError(f"{where}: include file {rel!r} not found in {root}")
    return path


def _assemble(name: str, root: Path) -> _Assembled:
    main = root / f"{name}.glsl"
    if not main.is_file():
        raise ShaderError(f"shader program {name!r} not found: no file {main}")
    files: list[Path] = []
    labels: list[str] = []
    out: list[str] = []

    def emit_file(path: Path, stack: list[Path]) -> None:
        number = len(files)
        files.append(path)
        label = _label(root, path)
        labels.append(label)
        lines = path.read_text(encoding="utf-8").splitlines()
        start = 0
        if number == 0:
            if not lines or lines[0].strip() != _VERSION:
                raise ShaderError(f"{label}:1: the first line must be '{_VERSION}'")
            start = 1
        out.append(f"#line {number * _LINE_STRIDE + start + 1} {number}")
        for index in range(start, len(lines)):
            text = lines[index]
            lineno = index + 1
            if lineno >= _LINE_STRIDE:
                raise ShaderError(f"{label}: longer than {_LINE_STRIDE - 1} lines")
            if text.lstrip().startswith("#version"):
                raise ShaderError(f"{label}:{lineno}: '#version' is allowed only on line 1 of a program file")
            match = _INCLUDE_RE.match(text)
            if match is None:
                if re.match(r"^\s*#\s*include\b", text):
                    raise ShaderError(f'{label}:{lineno}: malformed include; write #include "path.glsl"')
                out.append(text)
                continue
            target = _resolve(root, match.group(1), f"{label}:{lineno}")
            if target in stack:
                cycle = " -> ".join(_label(root, p) for p in [*stack[stack.index(target):], target])
                raise ShaderError(f"{label}:{lineno}: include cycle: {cycle}")
            if len(stack) > MAX_INCLUDE_DEPTH:
                raise ShaderError(f"{label}:{lineno}: includes nested deeper than {MAX_INCLUDE_DEPTH}")
            if target in files:
                out.append("")  # already spliced in: keep the line count
                continue
            emit_file(target, [*stack, target])
            out.append(f"#line {number * _LINE_STRIDE + lineno + 1} {number}")

    emit_file(main, [main])
    return _Assembled("\n".join(out) + "\n", tuple(files), tuple(labels))


def program_files(name: str, root: str | Path | None = None) -> list[Path]:
    """Return the program file ``<root>/<name>.glsl`` and every file it includes (absolute paths).

    The order is the order of first inclusion, program file first; the engine
    hashes these to key cached frames on shader code.
    """
    return list(_assemble(name, _root(root)).files)


def _define_lines(defines: dict | None) -> list[str]:
    lines = []
    for key, value in sorted((defines or {}).items()):
        if not isinstance(key, str) or not _NAME_RE.match(key) or key in STAGES:
            raise ShaderError(f"bad shader define name {key!r}")
        if value is None or value is True:
            text = "1"
        elif value is False:
            text = "0"
        elif isinstance(value, float):
            text = repr(value) if ("." in repr(value) or "e" in repr(value)) else f"{value!r}.0"
        elif isinstance(value, (int, str)):
            text = str(value)
        else:
            raise ShaderError(f"shader define {key}={value!r}: value must be bool, int, float or str")
        if "\n" in text:
            raise ShaderError(f"shader define {key}: value must be one line")
        lines.append(f"#define {key} {text}")
    return lines


def stage_sources(name: str, defines: dict | None = None, root: str | Path | None = None) -> dict[str, str]:
    """Return the full GLSL source of each stage of program ``name``, keyed by stage define.

    Useful to inspect what the driver is given; `load_program` compiles these.
    """
    asm = _assemble(name, _root(root))
    user = _define_lines(defines)
    present = [s for s in STAGES if s != "GEOMETRY_SHADER" or re.search(r"\bGEOMETRY_SHADER\b", asm.body)]
    return {s: "\n".join([_VERSION, f"#define {s}", *user, asm.body]) for s in present}


def _rewrite_log(log: str, labels: tuple[str, ...]) -> tuple[str, list[tuple[str, int]]]:
    stage = ""
    lines: list[str] = []
    locations: list[tuple[str, int]] = []
    for raw in log.splitlines():
        text = raw.strip()
        if not text or set(text) == {"="}:
            continue
        if text in ("GLSL Compiler failed", "GLSL Linker failed"):
            continue
        if text in ("vertex_shader", "fragment_shader", "geometry_shader"):
            stage = text.replace("_", " ")
            continue
        if text == "Program":
            stage = "link"
            continue
        for pattern in _LOG_RES:
            match = pattern.match(text)
            if match is None:
                continue
            encoded = int(match.group("line"))
            number, line = divmod(encoded, _LINE_STRIDE)
            label = labels[number] if number < len(labels) else f"<source {match.group('src')}>"
            msg = match.group("msg")
            if "kind" in pattern.groupindex:
                msg = f"{match.group('kind').lower()}: {msg}"
            locations.append((label, line))
            lines.append(f"{label}:{line}: {msg}" + (f" ({stage})" if stage else ""))
            break
        else:
            lines.append(f"{labels[0]}: {text}" + (f" ({stage})" if stage else ""))
    return "\n".join(lines), locations


_cache: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def load_program(
    name: str,
    defines: dict | None = None,
    ctx: moderngl.Context | None = None,
    root: str | Path | None = None,
) -> moderngl.Program:
    """Compile and link ``<root>/<name>.glsl`` (root defaults to the shipped ``shaders/``).

    Programs are cached per context by their final stage sources, so an edited
    file is recompiled and an unchanged one is not. Cached programs are shared:
    set uniforms before each draw rather than relying on earlier values.

    Raises
    ------
    ShaderError
        On a missing file, a bad include (missing, cyclic, too deep) or a
        compile/link failure; driver messages are mapped to ``file:line``.
    """
    import moderngl

    from .context import get_context

    ctx = ctx if ctx is not None else get_context()
    base = _root(root)
    sources = stage_sources(name, defines, base)
    key = tuple(sorted(sources.items()))
    per_ctx = _cache.setdefault(ctx, {})
    program = per_ctx.get(key)
    if program is not None:
        return program
    try:
        program = ctx.program(**{_STAGE_ARGS[s]: src for s, src in sources.items()})
    except moderngl.Error as exc:
        labels = _assemble(name, base).labels
        message, locations = _rewrite_log(str(exc), labels)
        raise ShaderError(f"shader program {name!r} failed to build:\n{message}", locations) from None
    per_ctx[key] = program
    return program
