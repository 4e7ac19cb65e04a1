"""Graph specs: YAML -> validated, frozen :class:`Graph`.

A graph file::

    mcflow: 1                     # checked first
    description: optional text
    style: streaks                # a preset name, a YAML file, a mapping with `base:` + sections,
                                  # or a morph {from: A, to: B, frames: [0, 60]} (mcflow.morph)
    nodes:
      source: {op: synthetic, params: {scene: bounce}}
      render: {op: render, inputs: {frames: source}, params: {opacity: 0.8}}

Every error names the file, the line and the node, and says how to fix it. YAML is read by
:mod:`mcflow.safeyaml` (no tags, aliases by reference, bounded size and depth, numbers as people
write them). Every param is checked against its op's annotation, range included, and a graph
whose declared work is absurd is refused before anything runs (:mod:`mcflow.budget`).
"""

from __future__ import annotations

import difflib
import math
from pathlib import Path
from collections.abc import Mapping
from typing import Any

from . import budget, morph
from . import style as stylelib
from .engine.graph import Graph, GraphCycle, NodeSpec, resolved_params, toposort
from .op import Op, check_value, is_finite, type_name, wire_error, with_default_range
from .presets import RANGES, load_style
from .reads import collect_reads
from .safeyaml import YamlError, line_of, load, read_text

VERSION = 1
TOP_KEYS = ("mcflow", "description", "style", "nodes")
NODE_KEYS = ("op", "inputs", "params")
MAX_NODES = 1000   # a graph of the paper's pipeline has about ten


class SpecError(ValueError):
    """A user error in a graph or an override; ``str()`` is the one-line message."""

    def __init__(self, message: str, file: str | None = None, line: int | None = None,
                 node: str | None = None):
        where = file or "<graph>"
        if line is not None:
            where += f":{line}"
        who = f" node '{node}':" if node else ""
        if file == "--set" and line is None and not node and message.startswith("--set "):
            text = message   # the message already names the override
        else:
            text = f"{where}:{who} {message}"
        super().__init__(_one_line(text))
        self.file, self.line, self.node = file, line, node


def _one_line(text: str, limit: int = 600) -> str:
    """Names from the file (a node called "a\nb") never break the one-line message."""
    text = "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _read_yaml(text: str, file: str) -> tuple[Any, dict]:
    try:
        doc = load(text)
    except YamlError as e:
        node = e.path[1] if len(e.path) > 2 and e.path[0] == "nodes" else None
        raise SpecError(e.message, file, e.line, node) from None
    return doc.data, doc.lines


def suggest(name: str, options) -> str:
    close = difflib.get_close_matches(str(name)[:100], [str(o) for o in options], n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _cut(text: str, limit: int = 80) -> str:
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _show(value: Any) -> str:
    """``repr(value)``, cut to one short line."""
    return _cut(repr(value))


# --------------------------------------------------------------------------- overrides
def parse_set(item: str) -> tuple[list[str], Any]:
    """``NODE.PARAM=VALUE``, ``style.SECTION.PARAM=VALUE`` or ``style=PRESET`` -> (dotted parts, YAML value)."""
    if "=" not in item:
        raise SpecError(f"--set {_cut(item)}: expected NAME.PARAM=VALUE", "--set")
    lhs, _, rhs = item.partition("=")
    parts = lhs.strip().split(".")
    if any(not p for p in parts) or (len(parts) < 2 and parts != ["style"]):
        raise SpecError(f"--set {_cut(item)}: expected NODE.PARAM=VALUE or style.SECTION.PARAM=VALUE",
                        "--set")
    try:
        value = load(rhs).data if rhs.strip() else ""
    except YamlError as e:
        if not e.syntax:   # a tag, an alias bomb, a deep structure: never fall back to text
            raise SpecError(f"--set {_cut(lhs)}=...: {e.message}", "--set") from None
        value = rhs
    return parts, value


# --------------------------------------------------------------------------- loading
def load_graph(path: str | Path, overrides: list[str] | tuple[str, ...] = (), *,
               ops: Mapping[str, Op]) -> Graph:
    """Read, override and validate a graph file; raise :class:`SpecError` on any user error.

    ``ops``: the ops a node may name (``mcflow.nodes.all_ops()``; :func:`mcflow.load_graph` passes it).
    """
    p = Path(path)
    file = str(path)
    try:
        text = read_text(p, "graph file")
    except YamlError as e:
        raise SpecError(e.message, file, e.line) from None
    return parse_graph(text, file=file, path=p, overrides=overrides, ops=ops)


def parse_graph(text: str, *, file: str = "<graph>", path: Path | None = None,
                overrides: list[str] | tuple[str, ...] = (), ops: Mapping[str, Op]) -> Graph:
    data, lines = _read_yaml(text, file)
    if not isinstance(data, dict):
        raise SpecError("a graph must be a YAML mapping starting with `mcflow: 1`", file, 1)
    if "mcflow" not in data:
        raise SpecError("missing the version key; add `mcflow: 1` as the first line", file, 1)
    version = data["mcflow"]
    if isinstance(version, bool) or version != VERSION:
        raise SpecError(f"unsupported graph version {_show(version)}; this mcflow reads `mcflow: {VERSION}`",
                        file, lines.get(("mcflow",)))
    for key in data:
        if key not in TOP_KEYS:
            raise SpecError(f"unknown top-level key {_show(key)}{suggest(key, TOP_KEYS)}; allowed: "
                            f"{', '.join(TOP_KEYS)}", file, lines.get((key,)))
    raw_nodes = data.get("nodes")
    if not isinstance(raw_nodes, dict) or not raw_nodes:
        raise SpecError("`nodes:` must be a mapping of node names to {op, inputs, params}", file,
                        lines.get(("nodes",), 1))
    if len(raw_nodes) > MAX_NODES:
        raise SpecError(f"the graph has {len(raw_nodes)} nodes; mcflow runs at most {MAX_NODES}", file,
                        lines.get(("nodes",), 1))
    nodes: dict[str, NodeSpec] = {}
    for name, body in raw_nodes.items():
        nodes[str(name)] = _node(name, body, ops, file, lines)

    sets = [parse_set(s) for s in overrides]
    style_sets = [(parts[1:], v, s) for (parts, v), s in zip(sets, overrides) if parts[0] == "style"]
    overridden: dict[tuple[str, str], str] = {}   # (node, param) -> the --set item that gave it
    for (parts, value), item in zip(sets, overrides):
        if parts[0] != "style":
            nodes = _apply_set(nodes, parts, value, item, ops)
            overridden[(parts[0], ".".join(parts[1:]))] = item

    for n in nodes.values():
        _check_node(n, nodes, ops, file, lines, overridden)
    try:
        order = toposort(nodes)
    except GraphCycle as e:
        raise SpecError(f"the graph has a cycle: {e}; remove one of these inputs", file,
                        nodes[e.cycle[0]].line, e.cycle[0]) from None
    with collect_reads() as style_files:
        style = _style(data.get("style"), style_sets, nodes, ops, file, lines, path)
    for n in nodes.values():
        try:
            budget.check_source(resolved_params(ops[n.op], n))
        except budget.BudgetError as e:
            raise SpecError(str(e), file, n.line, n.name) from None
    _say_unread_style(style, nodes, ops)
    if any(ops[n.op].style for n in nodes.values()):
        try:
            budget.check_style(style)
        except budget.BudgetError as e:
            raise SpecError(str(e), file, lines.get(("style",), 1)) from None
    desc = data.get("description") or ""
    return Graph(path=(path or Path(file)).absolute(), nodes=nodes, order=order, style=style,
                 overrides=tuple(overrides), description=str(desc), files=tuple(sorted(style_files)),
                 ops=dict(ops))


def _say_unread_style(style: dict, nodes: dict, ops: dict) -> None:
    """A style section set away from its defaults that no node of the graph reads is said, with the
    ops that would read it (a `deform` preset on a graph with no cell compositor draws nothing)."""
    from .log import warn

    read = {sec for n in nodes.values() for sec in ops[n.op].style}
    default = load_style("default")
    for sec, values in style.items():
        if sec in read or values == default.get(sec):
            continue
        readers = sorted(name for name, op in ops.items() if sec in op.style)
        warn(f"the style's '{sec}' section is set but no node of this graph reads it"
             + (f": add a node with op {' or '.join(readers)}" if readers else ""))


def _node(key: Any, body: Any, ops: dict[str, Op], file: str, lines: dict) -> NodeSpec:
    name = str(key)
    line = lines.get(("nodes", key), 1)

    def at(*path) -> int:
        return line_of(lines, ("nodes", key) + path) or line

    if not isinstance(body, dict):
        raise SpecError("a node must be a mapping {op: ..., inputs: {...}, params: {...}}", file, line, name)
    for k in body:
        if k not in NODE_KEYS:
            raise SpecError(f"unknown key {_show(k)}{suggest(k, NODE_KEYS)}; a node has op, inputs, params",
                            file, at(k), name)
    op = body.get("op")
    if not isinstance(op, str):
        raise SpecError("missing `op:`; name the operation this node runs", file, line, name)
    if op not in ops:
        raise SpecError(f"unknown op {_show(op)}{suggest(op, ops)}; run `mcflow ops` to list them",
                        file, at("op"), name)
    inputs = body.get("inputs") or {}
    params = body.get("params") or {}
    for what, val in (("inputs", inputs), ("params", params)):
        if not isinstance(val, dict):
            raise SpecError(f"`{what}:` must be a mapping", file, at(what), name)
    for k, v in inputs.items():
        if not isinstance(v, str):
            raise SpecError(f"input {_show(k)} must name another node", file, at("inputs", k), name)
    return NodeSpec(name=name, op=op, inputs={str(k): v for k, v in inputs.items()},
                    params={str(k): v for k, v in params.items()}, line=line)


def _apply_set(nodes: dict, parts: list[str], value: Any, item: str, ops: dict) -> dict:
    name, param = parts[0], ".".join(parts[1:])
    if name not in nodes:
        raise SpecError(f"--set {_cut(item)}: no node '{name}'{suggest(name, nodes)}", "--set")
    n = nodes[name]
    op = ops[n.op]
    if param not in op.params:
        raise SpecError(f"--set {_cut(item)}: op '{n.op}' has no param '{param}'"
                        f"{suggest(param, op.params)}", "--set", None, name)
    new = dict(nodes)
    new[name] = NodeSpec(n.name, n.op, n.inputs, {**n.params, param: value}, n.line)
    return new


def _param_error(k: str, ann: Any, value: Any, where: str = "") -> str:
    hint = ""
    if isinstance(value, float) and not math.isfinite(value):
        hint = "; NaN and infinity are not accepted"
    elif isinstance(value, float) and is_finite(value) and check_value(float(round(value)), ann):
        hint = "; write a whole number"
    return f"param '{k}' must be {type_name(with_default_range(ann))}, got {_show(value)}{where}{hint}"


def _check_node(n: NodeSpec, nodes: dict, ops: dict, file: str, lines: dict, overridden: dict) -> None:
    op = ops[n.op]
    known_inputs = {i.name for i in op.inputs}
    for k, src in n.inputs.items():
        line = line_of(lines, ("nodes", n.name, "inputs", k)) or n.line
        if k not in known_inputs:
            raise SpecError(f"unknown input {_show(k)} for op '{n.op}'{suggest(k, known_inputs)}; "
                            f"its inputs are: {', '.join(sorted(known_inputs)) or 'none'}", file, line, n.name)
        if src not in nodes:
            raise SpecError(f"input '{k}' names node {_show(src)}, which does not exist{suggest(src, nodes)}",
                            file, line, n.name)
        if src == n.name:
            raise SpecError(f"input '{k}' feeds the node into itself", file, line, n.name)
    for i in op.inputs:
        if i.name not in n.inputs and not i.optional:
            raise SpecError(f"missing input '{i.name}' for op '{n.op}'; wire it with `inputs: {{{i.name}: NODE}}`",
                            file, n.line, n.name)
        if i.name in n.inputs:
            src = nodes[n.inputs[i.name]]
            kinds = wire_error(i, ops[src.op])
            if kinds:
                raise SpecError(f"input '{i.name}' takes {kinds[0]}, but node '{src.name}' (op {src.op}) gives "
                                f"{kinds[1]}; wire a node that gives {kinds[0]}", file,
                                line_of(lines, ("nodes", n.name, "inputs", i.name)) or n.line, n.name)
    for k, v in n.params.items():
        line = line_of(lines, ("nodes", n.name, "params", k)) or n.line
        if k not in op.params:
            raise SpecError(f"unknown param {_show(k)} for op '{n.op}'{suggest(k, op.params)}; "
                            f"its params are: {', '.join(sorted(op.params)) or 'none'}", file, line, n.name)
        ann = op.params[k].annotation
        item = overridden.get((n.name, k))

        def fail(message: str) -> SpecError:
            if item is not None:   # the value came from the command line: say so, not the file's line
                return SpecError(f"--set {_cut(item)}: node '{n.name}': {message}", "--set")
            return SpecError(message, file, line, n.name)

        if op.per_frame and stylelib.is_keyframes(v):
            try:
                stylelib.check_keyframes(v, f"{n.name}.{k}")
            except stylelib.StyleError as e:
                raise fail(str(e)) from None
            bad = [(kf["value"], f" (keyframe at frame {kf['frame']})") for kf in v
                   if not check_value(kf["value"], ann)]
        else:
            bad = [] if check_value(v, ann) else [(v, "")]
        if bad:
            raise fail(_param_error(k, ann, *bad[0]))
    for p in op.params.values():
        if p.required and p.name not in n.params:
            raise SpecError(f"missing param '{p.name}' ({type_name(p.annotation)}) for op '{n.op}'; "
                            f"add it under `params:`", file, n.line, n.name)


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
    given = {".".join(parts): item for parts, _, item in sets}   # the last --set of a param wins
    try:
        if presets:   # --set style=PRESET replaces the graph's style (a file: relative to the cwd)
            raw, item = presets[-1]
            if not isinstance(raw, str) or not raw:
                raise SpecError(f"--set {_cut(item)}: expected style=PRESET (a preset name or a style "
                                "YAML file)", "--set")
            try:
                style: dict = load_style(raw, relative_to=Path.cwd())
            except stylelib.StyleError as e:
                raise SpecError(f"--set {_cut(item)}: {e}", "--set") from None
        elif raw is None:
            style = {}
        elif isinstance(raw, str):
            style = load_style(raw, relative_to=base_dir)
        elif morph.is_morph(raw):
            style = _morph(raw, schema, base_dir, nodes, ops)
        elif isinstance(raw, dict):
            body = dict(raw)
            base = body.pop("base", None)
            if base is not None and not (isinstance(base, str) and base):
                raise stylelib.StyleError(f"base: must name a preset or a .yaml file, got {_show(base)}")
            style = stylelib.merge(load_style(base, relative_to=base_dir) if base else {}, body)
        else:
            raise SpecError("`style:` must name a preset or be a mapping of sections", file, line)
        for parts, value, item in sets:
            if len(parts) != 2:
                raise SpecError(f"--set {_cut(item)}: expected style.SECTION.PARAM=VALUE", "--set")
            style = stylelib.set_value(style, ".".join(parts), value)
        return stylelib.validate(style, schema, RANGES)
    except stylelib.StyleError as e:
        if e.path in given and e.file is None:
            raise SpecError(f"--set {_show(given[e.path])[1:-1]}: {e}", "--set") from None
        keys = ("style",) + tuple((e.path or "").split(".")) + ((e.item,) if e.item is not None else ())
        if getattr(e, "where", None) is not None:
            keys = ("style",) + e.where
        sline = line_of(lines, keys) if e.path or getattr(e, "where", None) else line
        raise SpecError(str(e), file, sline or line) from None


def _morph(raw: Any, schema: dict, base_dir: Path, nodes: dict, ops: dict) -> dict:
    """A morph between styles (:mod:`mcflow.morph`), compiled into keyframes."""
    segs, overrides = morph.segments_of(raw)

    def load_end(ref):
        if isinstance(ref, str):
            return stylelib.validate(load_style(ref, relative_to=base_dir), schema, RANGES)
        body = dict(ref)
        base = body.pop("base", None)
        if base is not None and not (isinstance(base, str) and base):
            raise stylelib.StyleError(f"base: must name a preset or a .yaml file, got {_show(base)}")
        return stylelib.validate(stylelib.merge(load_style(base, relative_to=base_dir) if base else {}, body),
                                 schema, RANGES)

    whole = {s for n in nodes.values() if not ops[n.op].per_frame for s in ops[n.op].style}
    return morph.compile_morph(segs, load_end, schema, overrides, frozenset(whole))
