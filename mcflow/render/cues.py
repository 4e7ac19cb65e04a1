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
    buf = np.empty((h, w, 4), np.uint8)
    hidden = np.zeros((h, w), np.uint8)
    for g in groups:
        layer.clear()
        layer.lines(*g.lines.packed())
        layer.discs(*g.discs, blend="max")
        img = layer.read(buf)
        if mesh is not None and getattr(g, "warp", None) is not None:
            img = mesh.warp_layer(img, g.warp)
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
        if getattr(g, "hidden", None) is not None:
            img[g.hidden] = 0
        # the first group needs no compositing: over a transparent layer it is itself
        out = img.copy() if out is None else over_layers(out, img)
    return out if out is not None else np.zeros((h, w, 4), np.uint8)
