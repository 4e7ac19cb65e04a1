"""Ghost lines (paper Sec. 4.1): wide anti-aliased polylines, packed into segments and drawn as quads.

Ghosting lines mark a feature's trailing edge: wide anti-aliased polylines whose
colour and width are given per vertex (typically fading back in time). Each
segment is one instanced quad (``shaders/line.glsl``); where neighbouring
segments overlap at a joint a pixel is drawn by exactly one of them (the one
whose stroke is nearer), so a translucent polyline has uniform alpha along a
bend and its joints and ends are round. Overlaps between non-adjacent segments
of a self-crossing polyline are blended twice, as two strokes would be.

They are drawn into a `mcflow.render.layer.CueLayer` (with the discs of
`mcflow.render.discs`), blended with premultiplied "over".

Pixel convention (see ``shaders/lib/coords.glsl``): (x, y) pixels, origin
top-left, pixel (column j, row i) centred at (j, i).
"""

from __future__ import annotations


import moderngl
import numpy as np

from .discs import InstanceStream, Target
from .programs import load_program

# prev, p0, p1, next (2 each), colour at p0 and p1 (4 each), widths at prev, p0, p1, next
_FLOATS_PER_SEGMENT = 20
_LAYOUT = "2f 2f 2f 2f 4f 4f 4f/i"
_NAMES = ("in_prev", "in_p0", "in_p1", "in_next", "in_color0", "in_color1", "in_widths")
# A vertex nearer than this to its predecessor is merged into it: a zero-length segment has no
# direction, and the shader marks "no neighbour" by a neighbour point equal to the shared vertex.
MERGE_DISTANCE = 1.0 / 1024.0


def _as_line_inputs(points, colors, widths, offsets, closed):
    points = np.asarray(points, dtype=np.float32)
    if points.ndim != 2 or points.shape[1] != 2:
        raise ValueError(f"points must have shape (N, 2), got {points.shape}")
    n = points.shape[0]
    colors = np.asarray(colors, dtype=np.float32)
    if colors.shape == (4,):
        colors = np.broadcast_to(colors, (n, 4))
    if colors.shape != (n, 4):
        raise ValueError(f"colors must have shape ({n}, 4) or (4,) to match points, got {colors.shape}")
    widths = np.asarray(widths, dtype=np.float32)
    if widths.shape == ():
        widths = np.broadcast_to(widths, (n,))
    if widths.shape != (n,):
        raise ValueError(f"widths must have shape ({n},) or () to match points, got {widths.shape}")
    offsets = np.asarray(offsets)
    if offsets.ndim != 1 or offsets.shape[0] < 1:
        raise ValueError(f"offsets must have shape (P + 1,) with P >= 0, got {offsets.shape}")
    if offsets.dtype.kind not in "iu":
        raise ValueError(f"offsets must be integers, got dtype {offsets.dtype}")
    offsets = offsets.astype(np.int64)
    if offsets[0] != 0 or offsets[-1] != n or (np.diff(offsets) < 0).any():
        raise ValueError(
            f"offsets must be non-decreasing from 0 to len(points) = {n}, got {offsets[:3].tolist()}..."
            f"{offsets[-1]}"
        )
    count = offsets.shape[0] - 1
    if closed is None:
        closed = np.zeros(count, dtype=bool)
    else:
        closed = np.asarray(closed)
        if closed.shape != (count,) or closed.dtype != bool:
            raise ValueError(f"closed must be a bool array of shape ({count},), got {closed.dtype} {closed.shape}")
    if not (np.isfinite(points).all() and np.isfinite(colors).all() and np.isfinite(widths).all()):
        raise ValueError("points, colors and widths must be finite (found NaN or inf)")
    return points, colors, widths, offsets, closed


def _merged(points: np.ndarray, offsets: np.ndarray, closed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the vertices kept after merging near-duplicates, and the new offsets."""
    n = points.shape[0]
    counts = np.diff(offsets)
    keep = np.ones(n, dtype=bool)
    if n > 1:
        step = points[1:] - points[:-1]
        keep[1:] = np.einsum("ij,ij->i", step, step) >= MERGE_DISTANCE**2
    keep[offsets[:-1][counts > 0]] = True  # a polyline's first vertex always stays
    kept = np.flatnonzero(keep)
    new_offsets = np.searchsorted(kept, offsets)
    # A closed polyline whose last vertex repeats the first: the closing segment is the repeat.
    m = np.diff(new_offsets)
    ring = closed & (m >= 2)
    if ring.any():
        first, last = kept[new_offsets[:-1][ring]], kept[new_offsets[1:][ring] - 1]
        gap = points[last] - points[first]
        repeat = np.einsum("ij,ij->i", gap, gap) < MERGE_DISTANCE**2
        if repeat.any():
            drop = np.zeros(kept.shape[0], dtype=bool)
            drop[new_offsets[1:][ring][repeat] - 1] = True
            kept = kept[~drop]
            new_offsets = np.searchsorted(kept, offsets)
    return kept, new_offsets


def line_segments(points, colors, widths, offsets, closed=None) -> np.ndarray:
    """Build the per-segment instance rows the line shader draws (CPU side of `CueLayer.lines`).

    Parameters
    ----------
    points, colors, widths, offsets, closed
        As `CueLayer.lines`.

    Returns
    -------
    (S, 20) float32
        One row per segment, in polyline order: prev, p0, p1, next (x, y pixels each; a
        neighbour equal to its shared vertex means none), straight RGBA at p0 and p1,
        widths at prev, p0, p1, next. A one-vertex polyline is one row with p0 == p1.
    """
    points, colors, widths, offsets, closed = _as_line_inputs(points, colors, widths, offsets, closed)
    kept, off = _merged(points, offsets, closed)
    m = np.diff(off)
    # A closed polyline of two vertices would retrace its one segment: draw it open.
    cycle = closed & (m >= 3)
    seg_n = np.where(m <= 1, m, np.where(cycle, m, m - 1))
    total = int(seg_n.sum())
    rows = np.empty((total, _FLOATS_PER_SEGMENT), dtype=np.float32)
    if total == 0:
        return rows
    seg_start = np.cumsum(seg_n) - seg_n
    j = np.arange(total) - np.repeat(seg_start, seg_n)
    o = np.repeat(off[:-1], seg_n)
    mm = np.repeat(m, seg_n)
    cyc = np.repeat(cycle, seg_n)
    a = o + j
    b = np.where(cyc, o + (j + 1) % mm, o + np.minimum(j + 1, mm - 1))
    prev = np.where(cyc, o + (j - 1) % mm, np.where(j > 0, a - 1, a))
    nxt = np.where(cyc, o + (j + 2) % mm, np.where(j + 2 < mm, a + 2, b))
    a, b, prev, nxt = kept[a], kept[b], kept[prev], kept[nxt]
    rows[:, 0:2] = points[prev]
    rows[:, 2:4] = points[a]
    rows[:, 4:6] = points[b]
    rows[:, 6:8] = points[nxt]
    rows[:, 8:12] = colors[a]
    rows[:, 12:16] = colors[b]
    rows[:, 16] = widths[prev]
    rows[:, 17] = widths[a]
    rows[:, 18] = widths[b]
    rows[:, 19] = widths[nxt]
    return rows


class LineBatch:
    """The line program and its instance stream; draws segment rows into the bound target."""

    def __init__(self, ctx: moderngl.Context):
        program = load_program("line", ctx=ctx)
        self.stream = InstanceStream(ctx, program, _FLOATS_PER_SEGMENT, _LAYOUT, _NAMES)

    def draw(self, target: Target, rows: np.ndarray) -> None:
        n = rows.shape[0]
        if n == 0:
            return
        self.stream.staging(n)[:] = rows
        target.use()
        self.stream.draw(n, (target.width, target.height))

    def release(self) -> None:
        self.stream.release()
