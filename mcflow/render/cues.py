"""One frame's augmentation cell: each feature's cues drawn, hidden behind the features in front of
them, and stacked furthest first (paper Sec. 4.1 and 4.4)."""

from __future__ import annotations

import cv2
import numpy as np

from .composite import over_layers
from .layer import CueLayer


def draw_cues(layer: CueLayer, groups, mesh=None) -> np.ndarray:
    """Draw per-feature cue groups into one premultiplied RGBA layer.

    Parameters
    ----------
    layer : the GL layer to draw with (its size is the frame's).
    groups : iterable of objects with ``lines`` (``.packed()`` -> the arguments of
        :meth:`CueLayer.lines`), ``discs`` (centres, radii, colours), ``holes`` (list of (N, 2)
        frame pixel contours) and ``hidden`` ((H, W) bool or None: the occlusion buffer), furthest
        first (:func:`mcflow.cues.frame.frame_cues`); a group's ``warp`` (or None), its feature's
        deformation, is drawn with ``mesh``.
    mesh : :class:`mcflow.render.warp.WarpMesh` of the frame's size, or None: groups are not warped.

    Returns
    -------
    (H, W, 4) uint8 premultiplied RGBA. Ghost lines are composited "over"; streak discs are a
    swept brush (per-channel maximum), so a streak's opacity is its discs' own, however densely
    they overlap; a group is warped by its feature's deformation, then its pixels inside its holes
    and where it is hidden are cleared before it is stacked.
    """
    h, w = layer.height, layer.width
    out = None
    hidden = np.zeros((h, w), np.uint8)
    for g in groups:
        layer.clear()
        packed = g.lines.packed()
        layer.lines(*packed)
        layer.discs(*g.discs, blend="max")
        drawn = _drawn_box(packed, g.discs, w, h)
        img = layer.read_box(drawn)   # a few streaks cover a small part of the frame: read that part
        if mesh is not None and getattr(g, "warp", None) is not None:
            img, drawn = mesh.warp_box(img, g.warp, within=drawn)
        if g.holes:
            polys = [np.round(np.asarray(c, np.float64) * 4).astype(np.int32) for c in g.holes]
            for poly in polys:   # one at a time: fillPoly of several fills where they overlap even-odd
                cv2.fillPoly(hidden, [poly], 1, cv2.LINE_8, shift=2)
            # clear only the holes' bounding box (the mask is reset there for the next group)
            x0, y0, bw, bh = cv2.boundingRect(np.concatenate(polys) // 4)
            x0, y0 = max(x0 - 1, 0), max(y0 - 1, 0)
            box = np.s_[y0:y0 + bh + 3, x0:x0 + bw + 3]
            img[box][hidden[box].astype(bool)] = 0
            hidden[box] = 0
        if getattr(g, "hidden", None) is not None:   # inside the drawn box: the rest is empty
            x0, y0, x1, y1 = drawn
            img[y0:y1, x0:x1][g.hidden[y0:y1, x0:x1]] = 0
        # the first group needs no compositing: over a transparent layer it is itself; outside
        # its box a group is transparent, and "over" a transparent pixel keeps what is below
        if out is None:
            out = img
        else:
            x0, y0, x1, y1 = drawn
            out[y0:y1, x0:x1] = over_layers(out[y0:y1, x0:x1], img[y0:y1, x0:x1])
    return out if out is not None else np.zeros((h, w, 4), np.uint8)


_MARGIN = 4   # px beyond a disc's radius or half a line's width that anti-aliasing may reach


def _drawn_box(packed, discs, w: int, h: int) -> tuple[int, int, int, int]:
    """(x0, y0, x1, y1): a box holding every pixel the lines ``packed`` and the ``discs`` may touch."""
    points, _, widths, _, _ = packed
    centers, radii = np.asarray(discs[0], np.float64).reshape(-1, 2), np.asarray(discs[1], np.float64)
    reach = [(np.asarray(points, np.float64).reshape(-1, 2), 0.5 * np.asarray(widths, np.float64).reshape(-1)),
             (centers, np.broadcast_to(radii, (len(centers),)).astype(np.float64))]
    lo = [p - r[:, None] for p, r in reach if len(p)]
    hi = [p + r[:, None] for p, r in reach if len(p)]
    if not lo:
        return 0, 0, 0, 0
    lo, hi = np.min([a.min(0) for a in lo], 0), np.max([a.max(0) for a in hi], 0)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        return 0, 0, w, h
    x0, y0 = (max(int(np.floor(v)) - _MARGIN, 0) for v in lo)
    x1, y1 = min(int(np.ceil(hi[0])) + _MARGIN + 1, w), min(int(np.ceil(hi[1])) + _MARGIN + 1, h)
    return (x0, y0, x1, y1) if x1 > x0 and y1 > y0 else (0, 0, 0, 0)

