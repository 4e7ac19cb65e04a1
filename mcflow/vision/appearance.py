"""The tracker's appearance model: what Eq. (2) and the template search compare a frame against.

Eq. (2) of the paper is the energy of the LCAT from frame t to t' (``E[M_tt']``): the reference
appearance need not be frame F's. A feature whose texture changes as it moves (a rolling ball,
a turning body, motion blur) drifts off a frame-F-only reference within a few frames and then
settles on whatever background matches as poorly. So the reference is adaptive:

* the point values of Eq. (2) are a running blend of the frames tracked so far, learnt only from
  confident frames (``L`` well above the occlusion threshold) at a rate that grows with ``L``,
  so that an occluder that covers part of the feature is not learnt, and pulled back towards
  frame F a little every frame (the drift check: the model can never forget F);
* the template of the re-acquisition search is the last confident frame's crop of the feature
  (frame F's until then), so that the search finds what the feature looks like now.
"""

from __future__ import annotations

import cv2
import numpy as np

from .lcat import apply
from .lcat_fit import FeatureModel, appearance_image, centered_matrix, sample

LEARN_MIN = 0.6        # L below which a frame teaches the model nothing
LEARN_RATE = 0.5       # largest weight of the current frame in the blend (at L = 1)
ANCHOR = 0.05          # weight of frame F's values mixed back in every learning frame


class Template:
    """A crop of a feature's appearance and where it sits.

    Parameters
    ----------
    hs : (h, w, 2) float32 :func:`hs_image` crop.
    mask : (h, w) float32, 1 on the feature.
    to_ref : (3, 3) the crop's pixels -> frame-F compensated coordinates of the feature (for
        frame F this is the camera homography of F; for frame t, ``inv(M_t) H_t``).
    """

    def __init__(self, hs, mask, to_ref):
        self.hs, self.mask, self.to_ref = hs, mask, np.asarray(to_ref, np.float64)


def template_at_f(hs_f: np.ndarray, mask: np.ndarray, h_ref: np.ndarray) -> Template:
    """Frame F's template: the feature's bounding crop (2 px margin) of ``hs_f``."""
    ys, xs = np.nonzero(mask)
    x0, y0 = max(xs.min() - 2, 0), max(ys.min() - 2, 0)
    x1, y1 = xs.max() + 3, ys.max() + 3
    shift = np.array([[1.0, 0, x0], [0, 1.0, y0], [0, 0, 1]])
    return Template(hs_f[y0:y1, x0:x1].copy(), mask[y0:y1, x0:x1].astype(np.float32), h_ref @ shift)


def _warp(tmpl: Template, a: np.ndarray):
    """``tmpl`` warped by ``a`` (template crop pixels -> image pixels): (hs, mask, top-left) or None."""
    th, tw = tmpl.hs.shape[:2]
    corners = apply(a, np.array([[0, 0], [tw, 0], [0, th], [tw, th]], float))
    lo = np.floor(corners.min(axis=0))
    size = (np.ceil(corners.max(axis=0)) - lo + 1).astype(int)
    if np.any(size < 4) or np.any(size > 2000):
        return None
    shift = np.array([[1.0, 0, -lo[0]], [0, 1.0, -lo[1]], [0, 0, 1]]) @ a
    dsize = (int(size[0]), int(size[1]))
    hs = cv2.warpAffine(tmpl.hs, shift[:2], dsize, flags=cv2.INTER_LINEAR)
    mk = (cv2.warpAffine(tmpl.mask, shift[:2], dsize, flags=cv2.INTER_LINEAR) > 0.5).astype(np.float32)
    if mk.sum() < 8:
        return None
    return hs, mk, lo


def template_search(tmpl: Template, center, qp, rgb, h_cur, radius):
    """Centred parameters with the translation found by matching ``tmpl``, warped to the predicted
    scale and rotation ``qp``, over a window of ``radius`` px around the prediction (image pixels
    of frame t); None when the window leaves the image. This re-acquires a feature the motion
    model lost (a collision it did not foresee, a fall faster than the correspondences)."""
    a = np.linalg.inv(h_cur) @ centered_matrix(qp, center) @ tmpl.to_ref
    a = a / a[2, 2]
    warped = _warp(tmpl, a)
    if warped is None:
        return None
    tm_hs, tm, lo = warped
    size = np.array(tm.shape[::-1])
    h, w = rgb.shape[:2]
    r = int(np.ceil(min(radius, 2 * max(h, w))))
    x0, y0 = max(int(lo[0]) - r, 0), max(int(lo[1]) - r, 0)
    x1, y1 = min(int(lo[0]) + size[0] + r, w), min(int(lo[1]) + size[1] + r, h)
    if x1 - x0 < size[0] or y1 - y0 < size[1]:
        return None
    search = appearance_image(rgb[y0:y1, x0:x1], 1.0)
    return _match(search, (x0, y0), 1, tm_hs, tm, lo, qp, h_cur)[0]


def _match(search, origin, factor, hs, mk, lo, qp, h_cur):
    """``(q, score)``: pose ``qp`` moved by where template ``hs`` (mask ``mk``; its top-left at image
    ``lo`` when at ``qp``) matches ``search`` best (the appearance of the window at image
    ``origin``, both reduced by ``factor``), and the mean squared difference per template pixel
    there."""
    score = cv2.matchTemplate(search, hs, cv2.TM_SQDIFF, mask=cv2.merge([mk] * hs.shape[2]))
    best, _, loc, _ = cv2.minMaxLoc(score)
    d_img = np.array([origin[0] + loc[0] * factor - lo[0], origin[1] + loc[1] * factor - lo[1]], float)
    c_img = apply(np.linalg.inv(h_cur), np.asarray(qp, np.float64)[None, 2:4])[0] + d_img
    q = np.array(qp, np.float64)
    q[2:4] = apply(h_cur, c_img[None])[0]
    return q, float(best) / float(mk.sum())


def template_now(tmpl_f: Template, center, q, fine, origin, h_cur):
    """Frame t's template: frame F's mask carried to the pose ``q`` and the current colours
    under it, from the frame-t crop ``fine`` (pixel (0, 0) at image ``origin``); None when the
    feature is not wholly inside the crop."""
    m_t = centered_matrix(q, center)
    a = np.linalg.inv(h_cur) @ m_t @ tmpl_f.to_ref
    a = a / a[2, 2]
    warped = _warp(Template(tmpl_f.mask[..., None], tmpl_f.mask, tmpl_f.to_ref), a)
    if warped is None:
        return None
    _, mk, lo = warped
    x0, y0 = int(lo[0]) - origin[0], int(lo[1]) - origin[1]
    hh, ww = mk.shape
    if x0 < 0 or y0 < 0 or y0 + hh > fine.shape[0] or x0 + ww > fine.shape[1]:
        return None
    shift = np.array([[1.0, 0, lo[0]], [0, 1.0, lo[1]], [0, 0, 1]])
    return Template(fine[y0:y0 + hh, x0:x0 + ww].copy(), mk, np.linalg.inv(m_t) @ h_cur @ shift)


class AdaptiveModel:
    """Frame F's :class:`FeatureModel` (``fixed``) and its learnt copy (``model``) for one level.

    ``model`` is what Eq. (2) is evaluated on. :meth:`learn` blends the current frame's colours
    at the tracked pose into it (see the module docstring).
    """

    def __init__(self, fixed: FeatureModel):
        self.fixed = fixed
        self.model = FeatureModel(fixed.points, fixed.values.copy(), fixed.center, fixed.e_occ)

    def learn(self, q, img, origin, hinv, lik: float) -> None:
        """Blend ``img`` (the frame's :func:`hs_image` crop at ``origin``) sampled at pose ``q``
        into the model with weight ``LEARN_RATE * (L - LEARN_MIN) / (1 - LEARN_MIN)``."""
        if lik <= LEARN_MIN:
            return
        rate = LEARN_RATE * (lik - LEARN_MIN) / (1.0 - LEARN_MIN)
        comp, _ = self.model._geometry(np.asarray(q, np.float64))
        vals, valid = sample(img, apply(hinv, comp), origin)
        v = self.model.values
        v[valid] = (1.0 - rate) * v[valid] + rate * vals[valid]
        v += ANCHOR * (self.fixed.values - v)

    def copy(self) -> AdaptiveModel:
        """A fresh model (learnt nothing yet), for the other direction of time."""
        return AdaptiveModel(self.fixed)


def template_scan(tmpl: Template, center, poses, rgb, h_cur, centre, radius):
    """``[(q, score)]``, one per pose of ``poses`` (centred parameters): the pose moved to where
    ``tmpl``, warped to that pose's scale and rotation, matches best within ``radius`` px of
    ``centre`` (image px of frame t), and the mean squared difference per template pixel there
    (lower is better). The window's appearance is computed once, and the match runs on it reduced
    so that the template is about 16 px across (the caller refines what it finds). [] when the
    window leaves the image."""
    h, w = rgb.shape[:2]
    hinv = np.linalg.inv(h_cur)
    warps = []
    for qp in poses:
        a = hinv @ centered_matrix(qp, center) @ tmpl.to_ref
        warped = _warp(tmpl, a / a[2, 2])
        if warped is not None:
            warps.append((np.asarray(qp, np.float64), warped))
    if not warps:
        return []
    half = max(max(wp[1].shape) for _, wp in warps)
    r = int(np.ceil(min(radius, 2 * max(h, w)))) + half
    x0, y0 = int(max(centre[0] - r, 0)), int(max(centre[1] - r, 0))
    x1, y1 = int(min(centre[0] + r + 1, w)), int(min(centre[1] + r + 1, h))
    factor = max(1, half // 16)
    if (x1 - x0) // factor <= half // factor + 1 or (y1 - y0) // factor <= half // factor + 1:
        return []
    search = appearance_image(rgb[y0:y1, x0:x1], 1.0)
    if factor > 1:
        search = cv2.resize(search, ((x1 - x0) // factor, (y1 - y0) // factor), interpolation=cv2.INTER_AREA)
    out = []
    for qp, (hs, mk, lo) in warps:
        if factor > 1:
            size = (max(hs.shape[1] // factor, 2), max(hs.shape[0] // factor, 2))
            hs = cv2.resize(hs, size, interpolation=cv2.INTER_AREA)
            mk = (cv2.resize(mk, size, interpolation=cv2.INTER_AREA) > 0.5).astype(np.float32)
        if mk.sum() < 4 or hs.shape[0] > search.shape[0] or hs.shape[1] > search.shape[1]:
            continue
        out.append(_match(search, (x0, y0), factor, hs, mk, lo, qp, h_cur))
    return out
