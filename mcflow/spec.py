"""Graph specs: YAML -> validated, frozen :class:`Graph`.

A graph file::

    mcflow: 1                     # checked first
    description: optional text
    style: streaks                # a preset name, a YAML file, or a mapping with `base:` + sections
    nodes:
      source: {op: synthetic, params: {scene: bounce}}
      render: {op: render, inputs: {frames: source}, params: {opacity: 0.8}}

Every error names the file, the line and the node, and says how to fix it.
Only ``yaml.SafeLoader`` is used.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from . import style as stylelib
from .presets import load_style
from .engine.node import Op, load_ops
from .engine.types import check_value, coerce, type_name

VERSION = 1
TOP_KEYS = ("mcflow", "description", "style", "nodes")
NODE_KEYS = ("op", "inputs", "params")


class SpecError(ValueError):
    """A user error in a graph or an override; ``str()`` is the one-line message."""

    def __init__(self, message: str, file: str | None = None, line: int | None = None,
                 node: str | None = None):
        where = file or "<graph>"
        if line is not None:
            where += f":{line}"
        who = f" node '{node}':" if node else ""
        if file == "--set" and line is None and not node and message.startswith("--set "):
            super().__init__(message)   # the message already names the override
        else:
            super().__init__(f"{where}:{who} {message}")
        self.file, self.line, self.node = file, line, node


@dataclass(frozen=True)
class NodeSpec:
    name: str
    op: str
    inputs: dict[str, str]
    params: dict[str, Any]
    line: int


@dataclass(frozen=True)
class Graph:
    path: Path
    nodes: dict[str, NodeSpec]
    order: tuple[str, ...]
    style: dict[str, dict[str, Any]] = field(default_factory=dict)
    overrides: tuple[str, ...] = ()
    description: str = ""

    def op(self, name: str) -> Op:
        return load_ops()[self.nodes[name].op]


# --------------------------------------------------------------------------- YAML with lines
def _to_py(node: yaml.Node, file: str, lines: dict, path: tuple) -> Any:
    lines[path] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        out: dict = {}
        for k, v in node.value:
            key = yaml.SafeLoader(" ").construct_object(k) if not isinstance(k, yaml.ScalarNode) \
                else _scalar(k)
            if key in out:
                raise SpecError(f"duplicate key '{key}'; each key may appear once", file,
                                k.start_mark.line + 1, path[1] if len(path) > 1 and path[0] == "nodes" else None)
            out[key] = _to_py(v, file, lines, path + (key,))
            lines[path + (key,)] = k.start_mark.line + 1  # errors point at the key's line
        return out
    if isinstance(node, yaml.SequenceNode):
        return [_to_py(v, file, lines, path + (i,)) for i, v in enumerate(node.value)]
    return _scalar(node)


def _scalar(node: yaml.ScalarNode) -> Any:
    loader = yaml.SafeLoader("")
    try:
        return loader.construct_object(node, deep=True)
    finally:
        loader.dispose()


def _read_yaml(text: str, file: str) -> tuple[Any, dict]:
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        line = mark.line + 1 if mark else None
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise SpecError(f"not valid YAML: {problem}", file, line) from None
    lines: dict = {}
    if root is None:
        return None, lines
    return _to_py(root, file, lines, ()), lines


def _suggest(name: str, options) -> str:
    close = difflib.get_close_matches(str(name), [str(o) for o in options], n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


# --------------------------------------------------------------------------- overrides
def parse_set(item: str) -> tuple[list[str], Any]:
    """``NODE.PARAM=VALUE``, ``style.SECTION.PARAM=VALUE`` or ``style=PRESET`` -> (dotted parts, YAML value)."""
    if "=" not in item:
        raise SpecError(f"--set {item}: expected NAME.PARAM=VALUE", "--set")
    lhs, _, rhs = item.partition("=")
    parts = lhs.strip().split(".")
    if any(not p for p in parts) or (len(parts) < 2 and parts != ["style"]):
        raise SpecError(f"--set {item}: expected NODE.PARAM=VALUE or style.SECTION.PARAM=VALUE", "--set")
    try:
        value = yaml.safe_load(rhs) if rhs.strip() else ""
    except yaml.YAMLError:
        value = rhs
    return parts, value


# --------------------------------------------------------------------------- loading
def load_graph(path: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> Graph:
    """Read, override and validate a graph file; raise :class:`SpecError` on any user error."""
    p = Path(path)
    file = str(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SpecError("graph file not found; check the path", file) from None
    except (IsADirectoryError, UnicodeDecodeError) as e:
        raise SpecError(f"cannot read the graph: {e}", file) from None
    return parse_graph(text, file=file, path=p, overrides=overrides)


def parse_graph(text: str, *, file: str = "<graph>", path: Path | None = None,
                overrides: list[str] | tuple[str, ...] = ()) -> Graph:
    data, lines = _read_yaml(text, file)
    if not isinstance(data, dict):
        raise SpecError("a graph must be a YAML mapping starting with `mcflow: 1`", file, 1)
    if "mcflow" not in data:
        raise SpecError("missing the version key; add `mcflow: 1` as the first line", file, 1)
    if data["mcflow"] != VERSION:
        raise SpecError(f"unsupported graph version {data['mcflow']!r}; this mcflow reads `mcflow: {VERSION}`",
                        file, lines.get(("mcflow",)))
    for key in data:
        if key not in TOP_KEYS:
            raise SpecError(f"unknown top-level key '{key}'{_suggest(key, TOP_KEYS)}; allowed: {', '.join(TOP_KEYS)}",
                            file, lines.get((key,)))
    raw_nodes = data.get("nodes")
    if not isinstance(raw_nodes, dict) or not raw_nodes:
        raise SpecError("`nodes:` must be a mapping of node names to {op, inputs, params}", file,
                        lines.get(("nodes",), 1))
    ops = load_ops()
    nodes: dict[str, NodeSpec] = {}
    for name, body in raw_nodes.items():
        nodes[str(name)] = _node(str(name), body, ops, file, lines)

    sets = [parse_set(s) for s in overrides]
    style_sets = [(parts[1:], v, s) for (parts, v), s in zip(sets, overrides) if parts[0] == "style"]
    for (parts, value), item in zip(sets, overrides):
        if parts[0] != "style":
            nodes = _apply_set(nodes, parts, value, item, ops)

    for n in nodes.values():
        _check_node(n, nodes, ops, file, lines)
    order = _toposort(nodes, file, lines)
    style = _style(data.get("style"), style_sets, nodes, ops, file, lines, path)
    desc = data.get("description") or ""
    return Graph(path=(path or Path(file)).absolute(), nodes=nodes, order=order, style=style,
                 overrides=tuple(overrides), description=str(desc))


def _node(name: str, body: Any, ops: dict[str, Op], file: str, lines: dict) -> NodeSpec:
    line = lines.get(("nodes", name), 1)
    if not isinstance(body, dict):
        raise SpecError("a node must be a mapping {op: ..., inputs: {...}, params: {...}}", file, line, name)
    for key in body:
        if key not in NODE_KEYS:
            raise SpecError(f"unknown key '{key}'{_suggest(key, NODE_KEYS)}; a node has op, inputs, params",
                            file, lines.get(("nodes", name, key), line), name)
    op = body.get("op")
    if not isinstance(op, str):
        raise SpecError("missing `op:`; name the operation this node runs", file, line, name)
    if op not in ops:
        raise SpecError(f"unknown op '{op}'{_suggest(op, ops)}; run `mcflow ops` to list them",
                        file, lines.get(("nodes", name, "op"), line), name)
    inputs = body.get("inputs") or {}
    params = body.get("params") or {}
    for what, val in (("inputs", inputs), ("params", params)):
        if not isinstance(val, dict):
            raise SpecError(f"`{what}:` must be a mapping", file, lines.get(("nodes", name, what), line), name)
    for k, v in inputs.items():
        if not isinstance(v, str):
            raise SpecError(f"input '{k}' must name another node", file,
                            lines.get(("nodes", name, "inputs", k), line), name)
    return NodeSpec(name=name, op=op, inputs={str(k): v for k, v in inputs.items()},
                    params={str(k): v for k, v in params.items()}, line=line)


def _apply_set(nodes: dict, parts: list[str], value: Any, item: str, ops: dict) -> dict:
    name, param = parts[0], ".".join(parts[1:])
    if name not in nodes:
        raise SpecError(f"--set {item}: no node '{name}'{_suggest(name, nodes)}", "--set")
    n = nodes[name]
    op = ops[n.op]
    if param not in op.params:
        raise SpecError(f"--set {item}: op '{n.op}' has no param '{param}'{_suggest(param, op.params)}",
                        "--set", None, name)
    new = dict(nodes)
    new[name] = NodeSpec(n.name, n.op, n.inputs, {**n.params, param: value}, n.line)
    return new


def _check_node(n: NodeSpec, nodes: dict, ops: dict, file: str, lines: dict) -> None:
    op = ops[n.op]
    known_inputs = {i.name for i in op.inputs}
    for k, src in n.inputs.items():
        line = lines.get(("nodes", n.name, "inputs", k), n.line)
        if k not in known_inputs:
            raise SpecError(f"unknown input '{k}' for op '{n.op}'{_suggest(k, known_inputs)}; "
                            f"its inputs are: {', '.join(sorted(known_inputs)) or 'none'}", file, line, n.name)
        if src not in nodes:
            raise SpecError(f"input '{k}' names node '{src}', which does not exist{_suggest(src, nodes)}",
                            file, line, n.name)
        if src == n.name:
            raise SpecError(f"input '{k}' feeds the node into itself", file, line, n.name)
    for i in op.inputs:
        if i.name not in n.inputs and not i.optional:
            raise SpecError(f"missing input '{i.name}' for op '{n.op}'; wire it with `inputs: {{{i.name}: NODE}}`",
                            file, n.line, n.name)
    for k, v in n.params.items():
        line = lines.get(("nodes", n.name, "params", k), n.line)
        if k not in op.params:
            raise SpecError(f"unknown param '{k}' for op '{n.op}'{_suggest(k, op.params)}; "
                            f"its params are: {', '.join(sorted(op.params)) or 'none'}", file, line, n.name)
        ann = op.params[k].annotation
        if op.per_frame and stylelib.is_keyframes(v):
            try:
                stylelib.check_keyframes(v, f"{n.name}.{k}")
            except stylelib.StyleError as e:
                raise SpecError(str(e), file, line, n.name) from None
            bad = [(kf["value"], f" (keyframe at frame {kf['frame']})") for kf in v
                   if not check_value(kf["value"], ann)]
        else:
            bad = [] if check_value(v, ann) else [(v, "")]
        if bad:
            raise SpecError(f"param '{k}' must be {type_name(ann)}, got {bad[0][0]!r}{bad[0][1]}",
                            file, line, n.name)
    for p in op.params.values():
        if p.required and p.name not in n.params:
            raise SpecError(f"missing param '{p.name}' ({type_name(p.annotation)}) for op '{n.op}'; "
                            f"add it under `params:`", file, n.line, n.name)


def resolved_params(op: Op, spec: NodeSpec) -> dict[str, Any]:
    """The op's params: declared defaults overlaid by the node's values (coerced)."""
    out = {}
    for name, p in op.params.items():
        v = spec.params.get(name, p.default)
        if stylelib.is_keyframes(v):
            v = [{**kf, "value": coerce(kf["value"], p.annotation)} for kf in v]
        else:
            v = coerce(v, p.annotation)
        out[name] = v
    return out


def _toposort(nodes: dict[str, NodeSpec], file: str, lines: dict) -> tuple[str, ...]:
    order: list[str] = []
    state: dict[str, int] = {}

    def visit(name: str, stack: list[str]) -> None:
        if state.get(name) == 2:
            return
        if state.get(name) == 1:
            cycle = stack[stack.index(name):] + [name]
            raise SpecError(f"the graph has a cycle: {' -> '.join(cycle)}; remove one of these inputs",
                            file, nodes[name].line, name)
        state[name] = 1
        for src in nodes[name].inputs.values():
            visit(src, stack + [name])
        state[name] = 2
        order.append(name)

    for name in nodes:
        visit(name, [])
    return tuple(order)


def _style(raw: Any, sets: list, nodes: dict, ops: dict, file: str, lines: dict,
           path: Path | None) -> dict:
    # default.yaml is the full style schema; ops may add params of their own
    schema: dict[str, dict] = {k: dict(v) for k, v in load_style("default").items()}
    for n in nodes.values():
        for section, params in ops[n.op].style.items():
            schema.setdefault(section, {}).update(params)
    base_dir = (path or Path(file)).absolute().parent
    line = lines.get(("style",), 1)
    presets = [(v, item) for parts, v, item in sets if not parts]
    sets = [s for s in sets if s[0]]
    try:
        if presets:   # --set style=PRESET replaces the graph's style (a file: relative to the cwd)
            raw, item = presets[-1]
            if not isinstance(raw, str) or not raw:
                raise SpecError(f"--set {item}: expected style=PRESET (a preset name or a style YAML file)", "--set")
            try:
                style: dict = load_style(raw, relative_to=Path.cwd())
            except stylelib.StyleError as e:
                raise SpecError(f"--set {item}: {e}", "--set") from None
        elif raw is None:
            style = {}
        elif isinstance(raw, str):
            style = load_style(raw, relative_to=base_dir)
        elif isinstance(raw, dict):
            body = dict(raw)
            base = body.pop("base", None)
            style = load_style(base, relative_to=base_dir) if base else {}
            style = stylelib.merge(style, body)
        else:
            raise SpecError("`style:` must name a preset or be a mapping of sections", file, line)
        for parts, value, item in sets:
            if len(parts) != 2:
                raise SpecError(f"--set {item}: expected style.SECTION.PARAM=VALUE", "--set")
            style = stylelib.set_value(style, ".".join(parts), value)
        return stylelib.validate(style, schema)
    except stylelib.StyleError as e:
        sline = lines.get(("style",) + tuple(e.path.split(".")), line) if e.path else line
        raise SpecError(str(e), file, sline) from None
