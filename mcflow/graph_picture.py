"""``mcflow graph``: the DAG as text, SVG or PNG.

Pictures are laid out by Graphviz's ``dot`` where it is installed (edges routed round the boxes,
arrowheads of one size); without it (or with ``MCFLOW_GRAPHVIZ=0``), by a layered left-to-right
layout of mcflow's own, whose straight edges may cross a box.
"""

from __future__ import annotations

import html
import os
import shutil
import subprocess
from pathlib import Path

from .atomic import write_bytes, write_text
from .engine.graph import Graph

BOX_W, BOX_H, GAP_X, GAP_Y, MARGIN = 150, 44, 60, 22, 20


def layers(graph: Graph) -> dict[str, int]:
    """Column of each node: the longest input path from a source."""
    col: dict[str, int] = {}
    for name in graph.order:
        ins = graph.nodes[name].inputs.values()
        col[name] = 1 + max((col[s] for s in ins), default=-1)
    return col


def as_text(graph: Graph) -> str:
    """One line per node: ``name (op) <- inputs``, in run order."""
    lines = []
    for name in graph.order:
        n = graph.nodes[name]
        ins = ", ".join(f"{k}={v}" for k, v in n.inputs.items())
        lines.append(f"{name} ({n.op})" + (f" <- {ins}" if ins else ""))
    return "\n".join(lines)


def _dot_id(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def as_dot(graph: Graph) -> str:
    """The DAG in Graphviz's DOT language: one box per node (its name, and its op below), an edge
    per wired input, left to right in run order."""
    out = ["digraph mcflow {", "  rankdir=LR; nodesep=0.25; ranksep=0.5;",
           '  node [shape=box, style="rounded,filled", fillcolor="#eef3fb", color="#333355", '
           'fontname="Helvetica", fontsize=11, margin="0.15,0.06"];',
           '  edge [color="#555555", arrowsize=0.7];']
    for name in graph.order:
        label = f'<<b>{html.escape(name)}</b><br/><font color="#555555">{html.escape(graph.nodes[name].op)}</font>>'
        out.append(f"  {_dot_id(name)} [label={label}];")
    for name in graph.order:
        for src in graph.nodes[name].inputs.values():
            out.append(f"  {_dot_id(src)} -> {_dot_id(name)};")
    out.append("}")
    return "\n".join(out) + "\n"


def dot_picture(graph: Graph, fmt: str) -> bytes | None:
    """``dot -T<fmt>`` of :func:`as_dot` (``fmt``: ``svg`` or ``png``), or None where Graphviz is
    not installed, is turned off (``MCFLOW_GRAPHVIZ=0``) or fails."""
    exe = shutil.which("dot")
    if exe is None or os.environ.get("MCFLOW_GRAPHVIZ", "") == "0":
        return None
    try:
        done = subprocess.run([exe, f"-T{fmt}"], input=as_dot(graph).encode(), capture_output=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return done.stdout if done.returncode == 0 and done.stdout else None


def _layout(graph: Graph) -> tuple[dict[str, tuple[int, int]], int, int]:
    col = layers(graph)
    rows: dict[int, int] = {}
    pos = {}
    for name in graph.order:
        c = col[name]
        r = rows.get(c, 0)
        rows[c] = r + 1
        pos[name] = (MARGIN + c * (BOX_W + GAP_X), MARGIN + r * (BOX_H + GAP_Y))
    width = MARGIN * 2 + (max(col.values()) + 1) * (BOX_W + GAP_X) - GAP_X
    height = MARGIN * 2 + max(rows.values()) * (BOX_H + GAP_Y) - GAP_Y
    return pos, width, height


def as_svg(graph: Graph) -> str:
    pos, w, h = _layout(graph)
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" '
           'font-family="sans-serif" font-size="12">',
           '<defs><marker id="a" markerWidth="8" markerHeight="8" refX="8" refY="4" orient="auto">'
           '<path d="M0,0 L8,4 L0,8 z" fill="#555"/></marker></defs>']
    for name in graph.order:
        x1, y1 = pos[name]
        for src in graph.nodes[name].inputs.values():
            x0, y0 = pos[src]
            out.append(f'<line x1="{x0 + BOX_W}" y1="{y0 + BOX_H // 2}" x2="{x1}" y2="{y1 + BOX_H // 2}" '
                       'stroke="#555" marker-end="url(#a)"/>')
    for name in graph.order:
        x, y = pos[name]
        op = graph.nodes[name].op
        out.append(f'<rect x="{x}" y="{y}" width="{BOX_W}" height="{BOX_H}" rx="6" fill="#eef3fb" stroke="#335"/>')
        out.append(f'<text x="{x + BOX_W // 2}" y="{y + 18}" text-anchor="middle" font-weight="bold">'
                   f'{html.escape(name)}</text>')
        out.append(f'<text x="{x + BOX_W // 2}" y="{y + 34}" text-anchor="middle" fill="#555">'
                   f'{html.escape(op)}</text>')
    out.append("</svg>")
    return "\n".join(out)


def arrow_tip(a, b, px: float = 9.0) -> float:
    """``cv2.arrowedLine``'s ``tipLength`` (a share of the line) for a tip ``px`` long at any length."""
    length = max(((b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2) ** 0.5, 1.0)
    return min(0.5, px / length)


def as_png(graph: Graph, path: Path) -> None:
    import cv2
    import numpy as np

    pos, w, h = _layout(graph)
    img = np.full((h, w, 3), 255, np.uint8)
    for name in graph.order:
        x1, y1 = pos[name]
        for src in graph.nodes[name].inputs.values():
            x0, y0 = pos[src]
            a, b = (x0 + BOX_W, y0 + BOX_H // 2), (x1, y1 + BOX_H // 2)
            cv2.arrowedLine(img, a, b, (85, 85, 85), 1, cv2.LINE_AA, tipLength=arrow_tip(a, b))
    for name in graph.order:
        x, y = pos[name]
        cv2.rectangle(img, (x, y), (x + BOX_W, y + BOX_H), (251, 243, 238), -1)
        cv2.rectangle(img, (x, y), (x + BOX_W, y + BOX_H), (85, 51, 51), 1, cv2.LINE_AA)
        for text, dy, scale in ((name, 18, 0.5), (graph.nodes[name].op, 36, 0.4)):
            (tw, _), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, 1)
            cv2.putText(img, text, (x + (BOX_W - tw) // 2, y + dy), cv2.FONT_HERSHEY_SIMPLEX, scale,
                        (20, 20, 20), 1, cv2.LINE_AA)
    ok, buf = cv2.imencode(".png", img)
    if not ok:
        raise OSError(f"cannot encode {path}")
    write_bytes(path, buf.tobytes())


def write_picture(graph: Graph, path: str | Path) -> Path:
    """Write the DAG to ``path``: ``.svg`` or ``.png``."""
    p = Path(path)
    fmt = p.suffix.lower().lstrip(".")
    if fmt not in ("svg", "png"):
        raise ValueError(f"{path}: the picture must be .svg or .png")
    laid_out = dot_picture(graph, fmt)
    if laid_out is not None:
        write_bytes(p, laid_out)
    elif fmt == "svg":
        write_text(p, as_svg(graph))
    else:
        as_png(graph, p)
    return p
