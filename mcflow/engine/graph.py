"""The frozen graph the engine runs: nodes, their wires and params, the ops they name, in run order.

Built by :mod:`mcflow.spec` from YAML (or by hand); the engine only reads it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..keyframes import is_keyframes
from ..op import Op, coerce


@dataclass(frozen=True)
class NodeSpec:
    """One node: its op's name, its wires (input name -> producing node) and its params."""

    name: str
    op: str
    inputs: dict[str, str]
    params: dict[str, Any]
    line: int


@dataclass(frozen=True)
class Graph:
    """Nodes in topological ``order``, the resolved style, and the ops their ``op`` names refer to."""

    path: Path
    nodes: dict[str, NodeSpec]
    order: tuple[str, ...]
    style: dict[str, dict[str, Any]] = field(default_factory=dict)
    overrides: tuple[str, ...] = ()
    description: str = ""
    files: tuple[str, ...] = ()   # the style files read for it (inputs too: no output may overwrite them)
    ops: Mapping[str, Op] = field(default_factory=dict, compare=False, repr=False)

    def op(self, name: str) -> Op:
        return self.ops[self.nodes[name].op]

    def writers(self) -> list[str]:
        """The nodes that write a file (sink ops with a ``path`` param), in run order."""
        return [n for n in self.order if self.op(n).sink and "path" in self.op(n).params]


class GraphCycle(ValueError):
    """The wires form a cycle; ``cycle`` lists its nodes, the first repeated at the end."""

    def __init__(self, cycle: list[str]):
        super().__init__(" -> ".join(cycle))
        self.cycle = cycle


def toposort(nodes: Mapping[str, NodeSpec]) -> tuple[str, ...]:
    """Node names, each after every node it takes an input from; :class:`GraphCycle` if impossible.

    Iterative depth-first search: a long chain of nodes must not meet Python's recursion limit.
    """
    order: list[str] = []
    state: dict[str, int] = {}
    for root in nodes:
        if state.get(root) == 2:
            continue
        stack = [(root, iter(nodes[root].inputs.values()))]
        state[root] = 1
        while stack:
            name, srcs = stack[-1]
            src = next(srcs, None)
            if src is None:
                stack.pop()
                state[name] = 2
                order.append(name)
            elif state.get(src) == 1:
                path = [s for s, _ in stack]
                raise GraphCycle(path[path.index(src):] + [src])
            elif state.get(src) is None:
                state[src] = 1
                stack.append((src, iter(nodes[src].inputs.values())))
    return tuple(order)


def resolved_params(op: Op, spec: NodeSpec) -> dict[str, Any]:
    """The op's params: declared defaults overlaid by the node's values (coerced)."""
    out = {}
    for name, p in op.params.items():
        v = spec.params.get(name, p.default)
        if is_keyframes(v):
            v = [{**kf, "frame": int(kf["frame"]), "value": coerce(kf["value"], p.annotation)} for kf in v]
        else:
            v = coerce(v, p.annotation)
        out[name] = v
    return out
