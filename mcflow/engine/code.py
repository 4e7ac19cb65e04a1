"""Code identity of an op: a hash of the source that implements it.

The hash covers the op's module and every ``mcflow`` module it imports,
transitively (imports inside functions included), with docstrings and
comments stripped, so editing a comment is a cache hit and reverting an edit
is a hit again.  ``mcflow.engine`` and the op contract (``mcflow.op``) are
left out: they decide keys, they do not compute results.  Files an op declares
(``@node(files=...)``: its shader programs with what they include) are hashed
by content.
"""

from __future__ import annotations

import ast
import importlib.util
import os
import sys
from functools import lru_cache
from pathlib import Path

from ..hashing import hash_bytes, hash_struct

_SKIP = ("mcflow.engine", "mcflow.op", "mcflow.hashing")


_ROOT = Path(__file__).resolve().parents[1]  # the mcflow package folder


def _module_file(name: str) -> Path | None:
    """The source file of a module, found without importing it (or its package)."""
    parts = name.split(".")
    if parts[0] == "mcflow":
        base = _ROOT.joinpath(*parts[1:])
        for cand in (base.with_suffix(".py"), base / "__init__.py"):
            if cand.is_file():
                return cand
        return None
    mod = sys.modules.get(name)
    origin = getattr(getattr(mod, "__spec__", None), "origin", None)
    if origin:
        return Path(origin) if origin.endswith(".py") else None
    if len(parts) > 1:
        return None  # finding it would import its parent package; ops outside mcflow are imported already
    try:
        spec = importlib.util.find_spec(name)
    except (ImportError, ValueError):
        return None
    if spec is None or not spec.origin or not spec.origin.endswith(".py"):
        return None
    return Path(spec.origin)


def _stripped(path: Path) -> tuple[str, tuple[str, ...]]:
    raw = path.read_bytes()
    return _parse(path, hash_bytes(raw), raw)


@lru_cache(maxsize=None)
def _parse(path: Path, digest: str, raw: bytes) -> tuple[str, tuple[str, ...]]:
    """(hash of the source without docstrings/comments, mcflow modules it imports); cached by content."""
    tree = ast.parse(raw.decode("utf-8"))
    imports: set[str] = set()
    package = _package_of(path)
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Module)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(getattr(body[0], "value", None), ast.Constant) \
                    and isinstance(body[0].value.value, str):
                node.body = body[1:] or [ast.Pass()]
        if isinstance(node, ast.Import):
            imports.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = _resolve_from(node, package)
            if base:
                imports.add(base)
                imports.update(f"{base}.{a.name}" for a in node.names)
    mine = tuple(sorted(m for m in imports if m.split(".")[0] == "mcflow"))
    return hash_bytes(ast.dump(tree, include_attributes=False).encode()), mine


def _package_of(path: Path) -> str:
    parts = []
    p = path.parent
    while (p / "__init__.py").exists():
        parts.append(p.name)
        p = p.parent
    return ".".join(reversed(parts))


def _resolve_from(node: ast.ImportFrom, package: str) -> str | None:
    if node.level == 0:
        return node.module
    base = package.split(".")
    if node.level > 1:
        base = base[: -(node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def code_modules(module: str) -> dict[str, str]:
    """``module`` and every ``mcflow`` module it reaches through imports (function-local ones
    included; the engine and the op contract left out), each with the hash of its stripped source."""
    seen: dict[str, str] = {}
    todo = [module]
    while todo:
        name = todo.pop()
        if name in seen or name.startswith(_SKIP):
            continue
        path = _module_file(name)
        if path is None:
            continue  # a name imported from a module, not a module itself
        digest, deps = _stripped(path)
        seen[name] = digest
        todo.extend(deps)
    return seen


def module_hash(module: str) -> str:
    """Hash of ``module`` and the ``mcflow`` modules it reaches through imports."""
    return hash_struct(["mcflow.Code/1", sorted(code_modules(module).items())])


def files_hash(paths) -> str:
    """Hash of the contents of ``paths`` (an op's declared files), each named relative to the folder
    they share (so the key does not depend on where mcflow is installed)."""
    if not paths:
        return ""
    files = sorted({Path(p).resolve() for p in paths})
    base = Path(os.path.commonpath([f.parent for f in files]))
    return hash_struct(["mcflow.Files/1", [(f.relative_to(base).as_posix(), hash_bytes(f.read_bytes()))
                                           for f in files]])
