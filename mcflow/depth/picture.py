"""A picture of the occlusion graph, like the paper's Fig. 3 (OpenCV drawing, no matplotlib)."""

from __future__ import annotations

from collections.abc import Iterable

import cv2
import networkx as nx
import numpy as np

_FONT = cv2.FONT_HERSHEY_SIMPLEX
_INK = (20, 20, 20)
_GREY = (160, 160, 160)
_EDGE = (40, 70, 150)
_NEAR = (255, 236, 180)      # fill of unoccluded nodes
_FILL = (225, 235, 250)
_MARGIN, _LABEL_W, _LEGEND_H = 24, 84, 30


def _text(img, s: str, center, scale: float, colour, box: bool = False) -> None:
    (tw, th), base = cv2.getTextSize(s, _FONT, scale, 1)
    org = (int(np.rint(center[0] - tw / 2)), int(np.rint(center[1] + th / 2)))
    if box:
        cv2.rectangle(img, (org[0] - 3, org[1] - th - 3), (org[0] + tw + 3, org[1] + base), (255, 255, 255), -1)
    cv2.putText(img, s, org, _FONT, scale, colour, 1, cv2.LINE_AA)


def _dotted_circle(img, c, r: int, colour, n: int) -> None:
    for k in range(n):
        a0, a1 = 2 * np.pi * k / n, 2 * np.pi * (k + 0.5) / n
        cv2.ellipse(img, (int(c[0]), int(c[1])), (r, r), 0, np.degrees(a0), np.degrees(a1), colour, 2, cv2.LINE_AA)


def _curve(p: np.ndarray, q: np.ndarray, bend: float, n: int = 24) -> np.ndarray:
    """Quadratic Bezier from p to q whose control point is offset ``bend`` px to the left."""
    d = q - p
    normal = np.array([-d[1], d[0]]) / max(np.hypot(*d), 1e-9)
    ctrl = (p + q) / 2 + bend * normal
    s = np.linspace(0.0, 1.0, n)[:, None]
    return (1 - s) ** 2 * p + 2 * (1 - s) * s * ctrl + s ** 2 * q


def _detour(p: np.ndarray, q: np.ndarray, between: list, r: float, k: int, out: float = 0.0) -> np.ndarray | None:
    """A path from p to q around the nodes of the rows in between, or None when the straight
    line already clears them. It passes beside the nearer end of those rows (the ``k``-th detour
    alternates sides on a tie), ``out`` px further out, as a corner-cut (Chaikin) polyline."""
    if not between:
        return None
    b = np.array(between)
    x_line = p[0] + (b[:, 1] - p[1]) / (q[1] - p[1]) * (q[0] - p[0])
    if np.all(np.abs(b[:, 0] - x_line) > r + 12):
        return None
    left, right = b[:, 0].min() - r - 22 - out, b[:, 0].max() + r + 22 + out
    mid = x_line.mean()
    x = left if (mid - left, k % 2) < (right - mid, 1 - k % 2) else right
    rows = np.unique(b[:, 1])
    rows = rows if q[1] > p[1] else rows[::-1]
    path = np.vstack([p, np.c_[np.full(len(rows), x), rows], q])
    for _ in range(4):
        a, c = path[:-1], path[1:]
        cut = np.empty((2 * len(a), 2))
        cut[0::2], cut[1::2] = 0.75 * a + 0.25 * c, 0.25 * a + 0.75 * c
        path = np.vstack([path[:1], cut, path[-1:]])
    return path


def _clip_to_circles(path: np.ndarray, a: np.ndarray, b: np.ndarray, r: float) -> np.ndarray:
    keep = (np.hypot(*(path - a).T) >= r) & (np.hypot(*(path - b).T) >= r + 2)
    return path[keep] if keep.sum() >= 2 else path[[0, -1]]


def _polyline(img, path: np.ndarray, colour, dashed: bool) -> None:
    pts = np.round(path).astype(np.int32)
    for k in range(len(pts) - 1):
        if not dashed or k % 2 == 0:
            cv2.line(img, tuple(map(int, pts[k])), tuple(map(int, pts[k + 1])), colour, 2, cv2.LINE_AA)


def _arrowhead(img, path: np.ndarray, colour) -> None:
    tip, back = path[-1], path[max(0, len(path) - 3)]
    d = tip - back
    d = d / max(np.hypot(*d), 1e-9)
    n = np.array([-d[1], d[0]])
    tri = np.array([tip, tip - 11 * d + 5 * n, tip - 11 * d - 5 * n])
    cv2.fillConvexPoly(img, np.round(tri * 16).astype(np.int32), colour, cv2.LINE_AA, 4)


def _layout(nodes: list, codes: dict, union: nx.DiGraph) -> dict:
    """Slot (column, row) per node: weakly connected groups side by side, rows by depth code,
    each row ordered by the mean column of its predecessors (fewer crossings), then by name."""
    groups = sorted((sorted(c, key=str) for c in nx.weakly_connected_components(union)), key=lambda c: str(c[0]))
    slot, col0 = {}, 0
    for group in groups:
        rows: dict[int, list] = {}
        for n in group:
            rows.setdefault(codes[n], []).append(n)
        width = max(len(r) for r in rows.values())
        for code in sorted(rows):
            def bary(n, start=col0):
                xs = [slot[p][0] for p in union.predecessors(n) if p in slot]
                return (np.mean(xs) if xs else start, str(n))
            row = sorted(rows[code], key=bary)
            off = (width - len(row)) / 2
            for k, n in enumerate(row):
                slot[n] = (col0 + off + k, code)
        col0 += width + 0.5
    return slot


def draw_graph(g: nx.DiGraph, codes: dict[str, int], removed: Iterable[tuple] = ()) -> np.ndarray:
    """Draw the occlusion graph with its depth codes.

    Parameters
    ----------
    g : occlusion graph, edge ``i -> j`` (i occludes j) with ``weight``.
    codes : depth code per node of ``g`` (:func:`depth_codes`).
    removed : cycle edges ``(i, j, weight)`` taken out by :func:`break_cycles`; drawn dashed and
        grey (whether or not they are still in ``g``).

    Returns
    -------
    (H, W, 3) uint8 RGB: nodes in rows by depth code (nearest on top), arrows labelled with their
    weights, unoccluded nodes (no incoming edge) with a dotted outline, removed edges dashed grey.
    """
    nodes = list(g.nodes)
    missing = [n for n in nodes if n not in codes]
    if missing:
        raise ValueError(f"no depth code for node(s) {missing}")
    gone = {(u, v): w for u, v, w in removed}
    union = nx.DiGraph()
    union.add_nodes_from(nodes)
    union.add_edges_from(e for e in g.edges if e not in gone)
    union.add_edges_from(e for e in gone if e[0] in union and e[1] in union)
    scale = 0.5
    widest = max((cv2.getTextSize(str(n), _FONT, scale, 1)[0][0] for n in nodes), default=0)
    r = int(max(20, widest / 2 + 8))
    dx, dy = 2 * r + 56, 2 * r + 64
    slot = _layout(nodes, codes, union)
    n_cols = max((c for c, _ in slot.values()), default=0) + 1
    n_rows = max(codes[n] for n in nodes) + 1 if nodes else 1
    w = int(_LABEL_W + (n_cols + 1) * dx + _MARGIN)  # half a column each side for detours
    h = int(2 * _MARGIN + n_rows * dy + _LEGEND_H)
    img = np.full((h, max(w, 360), 3), 255, np.uint8)
    pos = {n: np.array([_LABEL_W + (c + 1.0) * dx, _MARGIN + (row + 0.5) * dy]) for n, (c, row) in slot.items()}
    for row in range(n_rows):
        _text(img, f"depth {row}", (_LABEL_W / 2, _MARGIN + (row + 0.5) * dy), scale, _GREY)

    n_bent, labels = 0, []
    for (u, v) in sorted(union.edges, key=lambda e: (str(e[0]), str(e[1]))):
        is_gone = (u, v) in gone
        p, q = pos[u], pos[v]
        rows_apart = abs(slot[u][1] - slot[v][1])
        # Straight where nothing is in the way; around the rows in between; bent apart when reciprocal.
        path = _detour(p, q, [pos[n] for n in nodes if min(slot[u][1], slot[v][1]) < slot[n][1]
                              < max(slot[u][1], slot[v][1])], r, n_bent, out=18.0 if is_gone else 0.0)
        if path is not None:
            n_bent += 1
        else:
            bend = 0.0
            size = min(0.28 * max(np.hypot(*(q - p)), dx), 0.9 * dx)
            if union.has_edge(v, u):
                bend = size  # each of a reciprocal pair to its own left: they separate
            elif rows_apart == 0:  # arc over the nodes of the row between them
                bend = (-1) ** n_bent * size
                n_bent += 1
            path = _curve(p, q, bend)
        path = _clip_to_circles(path, p, q, r)
        colour = _GREY if is_gone else _EDGE
        _polyline(img, path, colour, dashed=is_gone)
        _arrowhead(img, path, colour)
        weight = gone[(u, v)] if is_gone else g.edges[u, v].get("weight", 1)
        labels.append((str(weight), path[len(path) // 2], _GREY if is_gone else _INK))

    for n in nodes:
        c = tuple(int(np.rint(x)) for x in pos[n])
        unoccluded = g.in_degree(n) == 0
        cv2.circle(img, c, r, _NEAR if unoccluded else _FILL, -1, cv2.LINE_AA)
        if unoccluded:
            _dotted_circle(img, c, r, _INK, n=16)
        else:
            cv2.circle(img, c, r, _INK, 2, cv2.LINE_AA)
        _text(img, str(n), c, scale, _INK)
    for s, at, colour in labels:  # last: no later edge or node hides a weight
        _text(img, s, at, 0.45, colour, box=True)

    legend = "dotted: unoccluded   dashed grey: removed cycle edge   label: weight"
    _text(img, legend, (img.shape[1] / 2, h - _LEGEND_H / 2 - 4), 0.38, _GREY)
    return img
