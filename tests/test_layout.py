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


def module_name(path: Path) -> str:
    parts = path.relative_to(PKG.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in PKG.rglob("*.py")}


def mcflow_imports(path: Path) -> set[str]:
    """The mcflow modules ``path`` imports (function-local imports included), each resolved to a
    module file (``from pkg import name`` counts as ``pkg.name`` when that is a module)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    here = module_name(path).split(".")
    package = here if path.name == "__init__.py" else here[:-1]
    out: set[str] = set()

    def resolve(name: str) -> str | None:
        while name and name not in MODULES:
            name = name.rpartition(".")[0]
        return name or None

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = ".".join(package[:len(package) - node.level + 1] + [node.module or ""]) if node.level \
                else node.module or ""
            base = base.rstrip(".")
            names = [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base for a in node.names]
        else:
            continue
        out.update(m for m in map(resolve, (n for n in names if n.startswith("mcflow"))) if m)
    out.discard(module_name(path))
    return out


GRAPH = {m: mcflow_imports(p) for m, p in MODULES.items()}


def test_no_import_cycle_between_any_two_modules():
    import networkx as nx

    g = nx.DiGraph([(a, b) for a, deps in GRAPH.items() for b in deps])
    cycles = [sorted(c) for c in nx.strongly_connected_components(g) if len(c) > 1]
    assert not cycles, f"import cycles: {cycles}"


# the bottom layer: imports nothing of mcflow but each other
BOTTOM = {"mcflow.op", "mcflow.keyframes", "mcflow.hashing", "mcflow.log", "mcflow.reads", "mcflow.atomic",
          "mcflow.resources", "mcflow.budget", "mcflow.blobs"}


def layer_of(module: str) -> str:
    if module in BOTTOM:
        return "bottom"
    part = module.split(".")[1] if module.count(".") else ""
    return part if part in (*PURE, "engine", "nodes") else "top"


def test_the_op_contract_and_bottom_modules_import_only_each_other():
    for m in BOTTOM:
        assert GRAPH[m] <= BOTTOM, f"{m} imports {GRAPH[m] - BOTTOM}"
    assert GRAPH["mcflow.op"] == set(), GRAPH["mcflow.op"]


def test_engine_uses_only_the_op_contract_and_keyframes():
    """The engine knows nothing about video, styles' schema, YAML or which ops exist."""
    for m, deps in GRAPH.items():
        if layer_of(m) == "engine":
            bad = {d for d in deps if layer_of(d) not in ("engine", "bottom")}
            assert not bad, f"{m} imports {bad}"
            heavy = {n.split(".")[0] for n in imports(MODULES[m])} & {"cv2", "av", "moderngl", "yaml"}
            assert not heavy, f"{m} imports {heavy}"


def test_nodes_use_only_the_op_contract_and_the_pure_packages():
    for m, deps in GRAPH.items():
        if layer_of(m) == "nodes":
            bad = {d for d in deps if layer_of(d) not in (*PURE, "bottom", "nodes")}
            assert not bad, f"{m} imports {bad}"


def test_pure_packages_import_nothing_above_them():
    for m, deps in GRAPH.items():
        if layer_of(m) in PURE:
            bad = {d for d in deps if layer_of(d) not in (*PURE, "bottom")}
            assert not bad, f"{m} imports {bad}"


def test_spec_and_op_discovery_sit_above_the_engine():
    """Nothing below the top imports the graph builder, the style schema or finds the ops."""
    top_only = {"mcflow.spec", "mcflow.style", "mcflow.presets", "mcflow.safeyaml", "mcflow.cli", "mcflow"}
    for m, deps in GRAPH.items():
        if layer_of(m) != "top":
            assert not deps & top_only, f"{m} imports {deps & top_only}"
    finders = {m for m, p in MODULES.items() if "all_ops(" in p.read_text(encoding="utf-8")
               and m != "mcflow.nodes"}
    assert all(layer_of(m) == "top" for m in finders), finders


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


def test_no_private_name_is_imported_from_another_module():
    """What two modules share is public (or lives in the module that owns it)."""
    bad = []
    for m, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and (node.level or (node.module or "").startswith("mcflow")):
                bad += [f"{m} imports {a.name} from {node.module or '.'}" for a in node.names
                        if a.name.startswith("_") and not (a.name.startswith("__") and a.name.endswith("__"))]
    assert not bad, bad


def test_modules_stay_under_400_lines():
    for path in modules():
        n = len(path.read_text(encoding="utf-8").splitlines())
        assert n <= 400, f"{path.relative_to(PKG.parent)}: {n} lines; split it by what its parts do"


def test_each_equation_of_the_paper_has_one_home():
    """`Eq. (N):` opens the docstring of the one function that implements equation N (a newcomer's
    grep finds it)."""
    homes: dict[int, list[str]] = {}
    for m, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                doc = ast.get_docstring(node) or ""
                if doc.startswith("Eq. ("):
                    n = int(doc[len("Eq. ("):doc.index(")")])
                    homes.setdefault(n, []).append(f"{m}.{node.name}")
    for n in range(1, 10):
        assert len(homes.get(n, [])) == 1, (n, homes.get(n))
    assert all(len(v) == 1 for v in homes.values()), homes


def test_no_module_is_called_draw():
    """Each drawing module is named by what it draws (there were four `draw.py`s)."""
    assert not [p for p in modules() if p.name == "draw.py"]
