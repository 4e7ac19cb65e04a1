"""The feature's motion measured by dense optical flow (OpenCV's DIS) over its outline.

Eq. (2) and the Harris points of frame F measure a feature well while it looks as it did at F.
A car that turns towards the camera grows three-fold and shows another side: its frame-F points
leave it and its appearance no longer matches, so Eq. (2) reads "occluded" where nothing hides
it. The flow between two consecutive frames does not age. With the tracker's ``flow`` on, in a
frame where no candidate pose matches well (``L`` below 0.9), the pixels inside the feature's
outline are followed one frame by DIS, those that land on the feature's colours
(:meth:`.colormodel.ColorModel.at`) are kept, and RANSAC fits the similarity that moves most of
them (in compensated coordinates). Composed with the previous pose it is one more candidate pose,
and the inliers' share of the outline (relative to the share of feature colours inside it at F)
is its *support*: how much of the feature is seen moving together. A hidden part does not move
with the rest, so support falls with occlusion as ``L`` does; it does not fall with a change of
appearance. The tracker (:mod:`.tracker`) takes a pose the flow supports as measured, whatever
``L`` says.
"""

from __future__ import annotations

import cv2
import numpy as np

from .lcat import apply
from .lcat_fit import centered_matrix, lcat_to_centered, ransac_lcat
from .polygons import polygon_mask

MAX_POINTS = 400          # flow vectors sampled per feature and frame


def _dis():
    # A new instance per call: one that is reused carries state from its earlier calls into the
    # next (measured: the same frames gave other flow after another clip's), and results must
    # depend on their inputs alone.
    return cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_FAST)


def flow_points(gray_prev, gray_cur, poly, size: float):
    """``(src, dst)``, (N, 2) image px: up to :data:`MAX_POINTS` pixels inside ``poly`` (image px of
    the previous frame) on a regular grid, and where the dense flow takes them in the current
    frame; empty when the outline is outside the image."""
    h, w = gray_prev.shape
    pad = max(8.0, 0.5 * size)
    x0 = int(np.clip(np.floor(poly[:, 0].min() - pad), 0, w))
    y0 = int(np.clip(np.floor(poly[:, 1].min() - pad), 0, h))
    x1 = int(np.clip(np.ceil(poly[:, 0].max() + pad), 0, w))
    y1 = int(np.clip(np.ceil(poly[:, 1].max() + pad), 0, h))
    empty = np.zeros((0, 2)), np.zeros((0, 2))
    if x1 - x0 < 8 or y1 - y0 < 8:
        return empty
    mask = polygon_mask(poly - [x0, y0], (x1 - x0, y1 - y0))
    ys, xs = np.nonzero(mask)
    if len(xs) < 8:
        return empty
    step = max(1, int(np.ceil(len(xs) / MAX_POINTS)))
    ys, xs = ys[::step], xs[::step]
    flow = _dis().calc(np.ascontiguousarray(gray_prev[y0:y1, x0:x1]),
                       np.ascontiguousarray(gray_cur[y0:y1, x0:x1]), None)
    src = np.stack([xs + x0, ys + y0], axis=1).astype(np.float64)
    return src, src + flow[ys, xs].astype(np.float64)


def flow_pose(f, gray_prev, gray_cur, rgb, hinv_prev, h_cur, q_prev):
    """``(q, support)`` for feature ``f`` from pose ``q_prev`` in the previous frame: the pose the
    flow moves it to (centred parameters) and its support in [0, 1] (see the module docstring);
    None when too few flow vectors land on the feature. ``hinv_prev``: the previous frame's
    compensated -> image pixels; ``h_cur``: the current frame's image -> compensated pixels."""
    h_prev = np.linalg.inv(hinv_prev)
    m_prev = centered_matrix(q_prev, f.center)
    poly = apply(hinv_prev, apply(m_prev, f.outline))
    src, dst = flow_points(gray_prev, gray_cur, poly, f.size * float(np.exp(q_prev[0])))
    if len(src) < 8:
        return None
    hh, ww = rgb.shape[:2]
    inside = (dst[:, 0] >= 0) & (dst[:, 1] >= 0) & (dst[:, 0] <= ww - 1) & (dst[:, 1] <= hh - 1)
    on = inside & (f.color.at(rgb, dst) > 0.5)
    if on.sum() < 8:
        return None
    src_c, dst_c = apply(h_prev, src[on]), apply(h_cur, dst[on])
    tol = max(1.0, 0.03 * f.size * float(np.exp(q_prev[0])))
    m, inl = ransac_lcat(src_c, dst_c, threshold=tol)
    if m is None or inl.sum() < 8 or abs(np.linalg.det(m[:2, :2])) < 1e-6:
        return None
    q = lcat_to_centered(m @ m_prev, f.center)
    if not np.all(np.isfinite(q)):
        return None
    q[1] = q_prev[1] + (q[1] - q_prev[1] + np.pi) % (2 * np.pi) - np.pi
    return q, min(1.0, float(inl.sum()) / (len(src) * max(f.flow_ref, 1e-3)))


def near(f, q, q_ref) -> bool:
    """Whether pose ``q`` of feature ``f`` is within a tenth of its size (and 5% in scale) of ``q_ref``."""
    return abs(q[0] - q_ref[0]) < 0.05 and \
        float(np.hypot(*(q[2:4] - q_ref[2:4]))) < 0.1 * f.size * float(np.exp(q_ref[0])) + 1.0
