"""Architecture rules held by the code itself (DESIGN.md, Layout)."""

from __future__ import annotations

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "mcflow"
PURE = ("vision", "depth", "cues", "synth", "io", "render")


def imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                rel = path.relative_to(PKG.parent).with_suffix("").parts[:-node.level]
                out.add(".".join(rel + ((node.module,) if node.module else ())))
            elif node.module:
                out.add(node.module)
    return out


def modules():
    return sorted(PKG.rglob("*.py"))


def test_pure_packages_never_import_engine_or_nodes():
    for path in modules():
        part = path.relative_to(PKG).parts[0]
        if part in PURE:
            bad = {m for m in imports(path) if m.startswith(("mcflow.engine", "mcflow.nodes", "mcflow.cli"))}
            assert not bad, f"{path.relative_to(PKG)} imports {bad}"


def test_only_render_imports_moderngl():
    for path in modules():
        uses = any(m.split(".")[0] in ("moderngl", "glcontext") for m in imports(path))
        if uses:
            assert path.relative_to(PKG).parts[0] == "render", f"{path} imports moderngl"


def test_engine_finds_ops_only_through_load_ops():
    for path in (PKG / "engine").glob("*.py"):
        bad = {m for m in imports(path) if m.startswith("mcflow.nodes")}
        if path.name == "node.py":
            assert bad == {"mcflow.nodes"}, bad  # load_ops imports the package to register its ops
        else:
            assert not bad, f"{path.name} imports {bad} (ops are found through load_ops)"


def test_one_gl_context_maker():
    for path in modules():
        text = path.read_text(encoding="utf-8")
        if "create_context(" in text or "init_context(" in text:
            assert path.name == "context.py" and path.parent.name == "render", path


HEAVY = ("numpy", "cv2", "av", "moderngl", "scipy", "networkx")


def test_cli_start_up_stays_light():
    """Node, engine and CLI modules import heavy libraries inside functions, so a cached rerun
    (which only reads keys) starts fast; the pure packages may import them at the top."""
    light = [PKG / "cli.py", PKG / "spec.py", PKG / "style.py", *(PKG / "engine").glob("*.py"),
             *(PKG / "nodes").glob("*.py")]
    for path in light:
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in tree.body:
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level else []
            heavy = [n for n in names if n.split(".")[0] in HEAVY]
            assert not heavy, f"{path.relative_to(PKG)} imports {heavy} at module level"
