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


# Parsed results kept across processes (see :func:`use_memo`): ``key -> [hash, imports]``, where the
# key covers the file's bytes, its package and the Python version (``ast.dump`` differs between them).
_MEMO: dict[str, list] = {}
_MEMO_NEW: dict[str, list] = {}
_USED: set[str] = set()
MEMO_LIMIT = 4000


def use_memo(entries: dict | None) -> None:
    """Start from ``entries`` (what :func:`memo_entries` gave a previous run) instead of parsing."""
    _MEMO.clear()
    _MEMO_NEW.clear()
    _USED.clear()
    if isinstance(entries, dict):
        _MEMO.update({k: v for k, v in entries.items() if isinstance(v, list) and len(v) == 2})


def new_memo_entries() -> dict[str, list]:
    """Entries parsed in this process since :func:`use_memo`, to keep for the next one."""
    return dict(_MEMO_NEW)


def memo_entries() -> dict[str, list]:
    """The entries to keep: those this process used first, then the others it was given (other
    graphs' ops), at most :data:`MEMO_LIMIT` (old versions of edited files fall off the end)."""
    keys = [k for k in _MEMO if k in _USED] + [k for k in _MEMO if k not in _USED]
    return {k: _MEMO[k] for k in keys[:MEMO_LIMIT]}


def _stripped(path: Path) -> tuple[str, tuple[str, ...]]:
    raw = path.read_bytes()
    digest = hash_bytes(raw)
    key = hash_struct(["mcflow.CodeMemo/1", digest, _package_of(path), list(sys.version_info[:2])])
    hit = _MEMO.get(key)
    _USED.add(key)
    if hit is not None and isinstance(hit[0], str) and isinstance(hit[1], list):
        return hit[0], tuple(hit[1])
    out = _parse(path, digest, raw)
    _MEMO[key] = _MEMO_NEW[key] = [out[0], list(out[1])]
    return out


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
