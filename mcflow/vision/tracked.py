"""One tracked feature's state, and its model built at the outline frame F (paper Sec. 3.1): the
interior points of Eq. (2) with their appearance, the occlusion energy that sets lambda, the points
Lucas-Kanade follows, the templates and the colour model."""

from __future__ import annotations

import copy

import cv2
import numpy as np

from .appearance import AdaptiveModel, template_at_f
from .colormodel import ColorModel, color_points
from .kalman import LcatKalman
from .lcat import apply
from .lcat_fit import FeatureModel, appearance_image, sample
from .polygons import polygon_mask
from .tracks import polygon_centroid

GRID_POINTS = 200        # interior points of Eq. (2) per feature
MAX_CORNERS = 60


class TrackedFeature:
    """Everything tracked about one feature in one direction of time."""

    def __init__(self, name, fine, coarse, lk_ref, center, size, lam, q0, template, color):
        self.name, self.fine, self.coarse = name, fine, coarse   # AdaptiveModel (appearance.py)
        self.color = color                  # colormodel.ColorModel of frame F
        self.model = fine.model
        self.lk_ref, self.center, self.size, self.lam = lk_ref, center, size, lam
        self.template_f = template          # appearance.Template of frame F
        self.template = template            # ... of the last confident frame
        self.win = int(np.clip(2 * int(size / 6) + 1, 9, 21))   # LK window, odd, ~ size / 3
        self.kf = LcatKalman(q0)
        self.q_prev = q0
        self.coasting = 0                   # frames since the last confident estimate
        self.q_good = q0                    # the last estimate with L >= _CONFIDENT
        self.since_good = 0                 # frames since then
        self.v_good = np.zeros(2)           # the image velocity (compensated px/frame) then
        self.lost = False                   # out of the image, not yet re-acquired (reacquire.py)
        self.outline = None                 # the contour at frame F, compensated (init_feature)
        self.off = False                    # this frame's pose is occluded and off the feature's colours
        self.flow_ref = 1.0                 # share of feature colours inside the outline at F (flowfit.py)
        self.measured = False               # this frame's pose was measured (by the flow) though L is low

    def fresh(self) -> TrackedFeature:
        """A copy as it was at frame F (nothing learnt), for the other direction of time."""
        g = TrackedFeature(self.name, self.fine.copy(), self.coarse.copy(), self.lk_ref, self.center, self.size,
                           self.lam, self.q_prev.copy(), self.template_f, self.color)
        g.outline, g.flow_ref = self.outline, self.flow_ref
        return g

    def state(self) -> tuple:
        """A copy of what tracking changes (the learnt appearance, the filter, the counters), for
        :meth:`restore`."""
        return (self.fine.model.values.copy(), self.coarse.model.values.copy(), copy.deepcopy(self.kf),
                self.q_prev.copy(), self.coasting, self.q_good.copy(), self.since_good, self.v_good.copy(),
                self.lost, self.template)

    def restore(self, state: tuple) -> None:
        """Go back to a :meth:`state`: tracking goes on from there as it did then."""
        fine, coarse, kf, q_prev, self.coasting, q_good, self.since_good, v_good, self.lost, self.template = state
        self.fine.model.values[...] = fine
        self.coarse.model.values[...] = coarse
        self.kf = copy.deepcopy(kf)
        self.q_prev, self.q_good, self.v_good = q_prev.copy(), q_good.copy(), v_good.copy()


def mask_contour(mask: np.ndarray) -> np.ndarray:
    cnts, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    c = max(cnts, key=cv2.contourArea)
    c = cv2.approxPolyDP(c, 0.5, True)
    return c.reshape(-1, 2).astype(np.float64)


def grid_points(mask: np.ndarray, n: int) -> np.ndarray:
    ys, xs = np.nonzero(mask)
    step = max(1, int(np.sqrt(len(xs) / n)))
    keep = (xs % step == 0) & (ys % step == 0)
    return np.stack([xs[keep], ys[keep]], axis=1).astype(np.float64)


def init_feature(name, poly_img, rgb, gray, hs_fine, h_ref, points, lam):
    """Build the per-feature model at frame F. Returns (TrackedFeature, contour_ref)."""
    mask = polygon_mask(poly_img, (rgb.shape[1], rgb.shape[0]))  # outlines are shrink-wrapped upstream
    contour_img = mask_contour(mask)
    contour_ref = apply(h_ref, contour_img)
    center = polygon_centroid(contour_ref)
    size = 2.0 * np.sqrt(max(mask.sum(), 1) / np.pi)          # equivalent diameter, image px
    inner = cv2.erode(mask.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    if inner.sum() < 8:
        inner = mask
    grid_img = grid_points(inner, GRID_POINTS)
    grid_ref = apply(h_ref, grid_img)
    hs_coarse = appearance_image(rgb, coarse_sigma(size))
    vals_f = hs_fine[grid_img[:, 1].astype(int), grid_img[:, 0].astype(int)]
    vals_c = hs_coarse[grid_img[:, 1].astype(int), grid_img[:, 0].astype(int)]

    # E_occ: the points displaced by one diameter (8 directions) sample the surroundings.
    e_dirs = []
    for a in np.arange(8) * np.pi / 4:
        disp = grid_img + size * np.array([np.cos(a), np.sin(a)])
        v, ok = sample(hs_fine, disp)
        if ok.mean() > 0.5:
            e_dirs.append(float(((v[ok] - vals_f[ok]) ** 2).sum(axis=1).mean()))
    v, ok = sample(hs_fine, grid_img + 0.5)
    e_self = float(((v[ok] - vals_f[ok]) ** 2).sum(axis=1).mean()) if ok.any() else 0.0
    # The most similar quarter of the surroundings, not their mean: on real video the feature
    # is lost onto the background that resembles it most (grass, not the sky above it).
    e_occ = float(np.percentile(e_dirs, 25)) if e_dirs else 0.1
    e_occ = max(e_occ, 4.0 * e_self, 1e-4)
    if lam is None:
        lam = 2.0 * np.log(2.0) / (e_self + e_occ)

    lk_mask = cv2.erode(mask.astype(np.uint8), np.ones((5, 5), np.uint8))
    if points == "color":
        lk_img = color_points(hs_fine, mask)
    else:
        c = cv2.goodFeaturesToTrack(gray, MAX_CORNERS, 0.01, max(3.0, size / 12), mask=lk_mask,
                                    blockSize=5)
        lk_img = np.zeros((0, 2)) if c is None else c.reshape(-1, 2).astype(np.float64)
    if len(lk_img) < 8:   # a flat feature: let LK try a sparse grid too (flat points fail LK's test)
        lk_img = np.vstack([lk_img, grid_points(lk_mask.astype(bool) if lk_mask.any() else mask, 30)])
    q0 = np.array([0.0, 0.0, center[0], center[1]])
    feat = TrackedFeature(name, AdaptiveModel(FeatureModel(grid_ref, vals_f, center, e_occ)),
                    AdaptiveModel(FeatureModel(grid_ref, vals_c, center, e_occ)), apply(h_ref, lk_img),
                    center, size, lam, q0, template_at_f(hs_fine, mask, h_ref),
                    ColorModel(rgb, mask, h_ref, grid_ref, center, size))
    feat.outline = contour_ref
    ys, xs = np.nonzero(mask)
    # The share of the outline's pixels in the feature's colours at F: what the flow's support
    # (flowfit.py) is measured against.
    feat.flow_ref = float((feat.color.at(rgb, np.stack([xs, ys], axis=1)) > 0.5).mean())
    return feat, contour_ref


def coarse_sigma(size: float) -> float:
    """Blur (px) of the coarse level, used when no correspondences guide the refinement."""
    return max(2.0, 0.08 * size)
