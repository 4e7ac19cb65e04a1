"""``mcflow graph``: the DAG as text, SVG or PNG (a layered left-to-right layout)."""

from __future__ import annotations

import html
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


def as_png(graph: Graph, path: Path) -> None:
    import cv2
    import numpy as np

    pos, w, h = _layout(graph)
    img = np.full((h, w, 3), 255, np.uint8)
    for name in graph.order:
        x1, y1 = pos[name]
        for src in graph.nodes[name].inputs.values():
            x0, y0 = pos[src]
            cv2.arrowedLine(img, (x0 + BOX_W, y0 + BOX_H // 2), (x1, y1 + BOX_H // 2), (85, 85, 85), 1,
                            cv2.LINE_AA, tipLength=0.04)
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
    if p.suffix.lower() == ".svg":
        write_text(p, as_svg(graph))
    elif p.suffix.lower() == ".png":
        as_png(graph, p)
    else:
        raise ValueError(f"{path}: the picture must be .svg or .png")
    return p
