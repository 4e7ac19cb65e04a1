"""The tracker's colour model: a foreground/background colour posterior and the outline's fit to it.

Eq. (2) compares the feature's interior with a stored appearance. On real video that alone has
two failure modes: a feature whose texture changes (a rolling ball, a spinning pendulum bob, motion
blur) matches its own stored texture poorly anywhere, and a shrinking outline fits any uniform
part of the feature (nothing in Eq. (2) sees the feature's boundary), so scale collapses.

Both are answered by what the feature's colours are *not*: at frame F the colour histograms of
the feature and of a ring around it give every colour a posterior ``P(feature | colour)``. The
feature's interior points should land on high ``P`` and a ring of points just outside its
outline, carried by the same LCAT, on low ``P``. The texture may change as it likes so long as
its colours stay, and the ring pins the outline's boundary, i.e. its position and its scale. The
same posterior, correlated with the feature's interior-minus-ring kernel over a wide window, is a
search that finds the feature after any jump the motion model did not foresee.
"""

from __future__ import annotations

import cv2
import numpy as np

from .lcat import apply
from .lcat_fit import homography_jacobian, hs_image, sample

_HS_BINS = 16          # per axis of the (S cos H, S sin H) plane
_V_BINS = 4            # value bins (grey features: white vs grey vs black)
SIGMA_P = 0.35         # robust scale of posterior residuals in LM
_BLUR = 1.5            # px, smooths the posterior so that LM has gradients


def _codes(rgb: np.ndarray) -> np.ndarray:
    hs = hs_image(rgb, 0.0)
    idx = np.clip(((hs + 1.0) * 0.5 * _HS_BINS).astype(np.int32), 0, _HS_BINS - 1)
    v = np.clip((cv2.max(cv2.max(rgb[..., 0], rgb[..., 1]), rgb[..., 2]).astype(np.int32) * _V_BINS) // 256, 0, _V_BINS - 1)
    return (idx[..., 0] * _HS_BINS + idx[..., 1]) * _V_BINS + v


def _ring_points(mask: np.ndarray, size: float, n: int) -> np.ndarray:
    """(K, 2) image points of a band outside ``mask``: a 2 px gap, then ~0.2 feature diameters."""
    gap = 2
    width = int(max(4, round(0.2 * size)))
    k_in = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * gap + 1,) * 2)
    k_out = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * (gap + width) + 1,) * 2)
    m = mask.astype(np.uint8)
    band = cv2.dilate(m, k_out).astype(bool) & ~cv2.dilate(m, k_in).astype(bool)
    ys, xs = np.nonzero(band)
    step = max(1, int(np.sqrt(len(xs) / n)))
    keep = (xs % step == 0) & (ys % step == 0)
    return np.stack([xs[keep], ys[keep]], axis=1).astype(np.float64)


class ColorModel:
    """Frame F's colour posterior and the interior/ring points it is evaluated at.

    Parameters
    ----------
    rgb : (H, W, 3) uint8 frame F.
    mask : (H, W) bool, the feature in frame F.
    h_ref : (3, 3) frame-F image -> compensated pixels.
    inner_ref : (N, 2) the feature's interior points (frame-F compensated), Eq. (2)'s points.
    center : (2,) reference centre of the centred parameters.
    size : feature diameter (image px).
    """

    def __init__(self, rgb, mask, h_ref, inner_ref, center, size):
        codes = _codes(rgb)
        nb = _HS_BINS * _HS_BINS * _V_BINS
        ring_m = cv2.dilate(mask.astype(np.uint8), np.ones((3, 3), np.uint8) if size < 6 else
                            cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (int(size) | 1,) * 2)).astype(bool)
        ring_m &= ~cv2.dilate(mask.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
        hf = np.bincount(codes[mask], minlength=nb).astype(np.float64)
        hb = np.bincount(codes[ring_m], minlength=nb).astype(np.float64)
        hf /= max(hf.sum(), 1.0)
        hb /= max(hb.sum(), 1.0)
        # A colour seen in neither is undecided (0.5); a few counts move it steadily.
        eps = 1e-3
        lut = ((hf + eps) / (hf + hb + 2 * eps)).astype(np.float32)
        # Per frame the posterior is one lookup of 5-bit-per-channel RGB: the colour bins of every
        # RGB cell are computed once here.
        cells = (np.arange(32, dtype=np.uint16) * 8 + 4).astype(np.uint8)
        r, g, b = np.meshgrid(cells, cells, cells, indexing="ij")
        self.lut = lut[_codes(np.stack([r, g, b], axis=-1).reshape(-1, 1, 3))].ravel()
        self.center = np.asarray(center, np.float64)
        self.inner = np.asarray(inner_ref, np.float64)
        self.ring = apply(h_ref, _ring_points(mask, size, max(40, len(inner_ref) // 2)))
        self.pts = np.vstack([self.inner, self.ring])
        self.target = np.concatenate([np.ones(len(self.inner)), np.zeros(len(self.ring))]).astype(np.float32)
        # Each set weighs the same, whatever its number of points.
        self.weight = np.concatenate([np.full(len(self.inner), 0.5 / max(len(self.inner), 1)),
                                      np.full(len(self.ring), 0.5 / max(len(self.ring), 1))])
        p = self.posterior(rgb)
        e_self = self._energy_at(apply(np.linalg.inv(h_ref), self.pts), p, (0, 0))
        shifts = []
        for a in np.arange(8) * np.pi / 4:
            d = size * np.array([np.cos(a), np.sin(a)])
            shifts.append(self._energy_at(apply(np.linalg.inv(h_ref), self.pts) + d, p, (0, 0)))
        self.e_self = float(e_self)
        self.e_occ = float(max(np.percentile(shifts, 25), e_self + 0.05))

    def posterior(self, rgb: np.ndarray) -> np.ndarray:
        """(h, w, 1) float32 ``P(feature | colour)`` of an RGB frame or crop, blurred."""
        c = rgb >> 3
        p = self.lut[(c[..., 0].astype(np.intp) << 10) | (c[..., 1].astype(np.intp) << 5) | c[..., 2]]
        return cv2.GaussianBlur(p, (0, 0), _BLUR)[..., None]

    def at(self, rgb: np.ndarray, pts: np.ndarray) -> np.ndarray:
        """(N,) unblurred ``P(feature | colour)`` of the pixels of ``rgb`` nearest the image points
        ``pts`` (N, 2) (clipped to it)."""
        ij = np.rint(pts).astype(np.intp)
        np.clip(ij, 0, [rgb.shape[1] - 1, rgb.shape[0] - 1], out=ij)
        c = rgb[ij[:, 1], ij[:, 0]] >> 3
        return self.lut[(c[:, 0].astype(np.intp) << 10) | (c[:, 1].astype(np.intp) << 5) | c[:, 2]]

    def _energy_at(self, img_pts, p, origin) -> float:
        v, ok = sample(p, img_pts, origin)
        d2 = np.where(ok, (v[:, 0] - self.target) ** 2, 0.25)
        return float((self.weight * d2).sum())

    def _geometry(self, q):
        s, th = np.exp(q[0]), q[1]
        c, sn = np.cos(th) * s, np.sin(th) * s
        d = self.pts - self.center
        rel = np.stack([c * d[:, 0] - sn * d[:, 1], sn * d[:, 0] + c * d[:, 1]], axis=1)
        return rel + q[2:4], rel

    def energy(self, q, p, origin, hinv) -> float:
        """Weighted mean squared posterior error at centred parameters ``q``: 0 for a perfect fit,
        about :attr:`e_occ` when the outline sits on the feature's surroundings."""
        comp, _ = self._geometry(np.asarray(q, np.float64))
        return self._energy_at(apply(hinv, comp), p, origin)

    def normalized(self, q, p, origin, hinv) -> float:
        """:meth:`energy` on the scale of a replaced feature (0 matched, 1 replaced)."""
        return (self.energy(q, p, origin, hinv) - self.e_self) / (self.e_occ - self.e_self)

    def residuals(self, p, origin, hinv, strength: float):
        """``f(q) -> (r, J)`` for :meth:`FeatureModel.refine`'s ``extra`` term: the posterior
        residuals of interior and ring points over :data:`SIGMA_P`, scaled by ``strength``
        (the equivalent number of residuals of the photometric term they weigh as)."""
        w = np.sqrt(self.weight * strength) / SIGMA_P

        def fun(q):
            comp, rel = self._geometry(q)
            pimg, dpdq = homography_jacobian(hinv, comp)
            v, ok, gx, gy = sample(p, pimg, origin, grad=True)
            r = (v[:, 0] - self.target) * ok * w
            g = np.stack([gx[:, 0], gy[:, 0]], axis=1)[:, None, :] @ dpdq       # (N, 1, 2)
            g = g[:, 0] * (ok * w)[:, None]
            jac = np.empty((len(comp), 4))
            jac[:, 0] = g[:, 0] * rel[:, 0] + g[:, 1] * rel[:, 1]
            jac[:, 1] = -g[:, 0] * rel[:, 1] + g[:, 1] * rel[:, 0]
            jac[:, 2], jac[:, 3] = g[:, 0], g[:, 1]
            return r, jac
        return fun

    def search(self, q, rgb, hinv, radius: float, *, edges: bool = False):
        """``(centre, score)``: the centre (image px of frame t) maximising the interior-minus-ring
        posterior over a window of ``radius`` px around pose ``q`` (the feature's kernel at
        ``q``'s scale and rotation), and that score (1: all interior on the feature's colours,
        all ring off them); None when the window leaves the image. ``edges``: centres whose kernel
        reaches past the window count too (what lies beyond scores as background), so a feature
        coming back into view is found while part of it is still outside."""
        c_img = apply(hinv, np.asarray(q[2:4], np.float64)[None])[0]
        h, w = rgb.shape[:2]
        comp, _ = self._geometry(q)
        pim = apply(hinv, comp) - c_img
        half = float(np.max(np.abs(pim))) + 2
        r = int(np.ceil(radius + half))
        x0, y0 = int(max(c_img[0] - r, 0)), int(max(c_img[1] - r, 0))
        x1, y1 = int(min(c_img[0] + r + 1, w)), int(min(c_img[1] + r + 1, h))
        # A coarse search is enough (LM refines it): the kernel is kept at ~32 px across.
        step = max(1, int(half // 16))
        k = int(2 * np.ceil(half / step) + 1)
        if (x1 - x0) // step < k or (y1 - y0) // step < k:
            return None
        sub = rgb[y0:y1, x0:x1]
        if step > 1:
            sub = cv2.resize(sub, ((x1 - x0) // step, (y1 - y0) // step), interpolation=cv2.INTER_AREA)
        p = self.posterior(sub)[..., 0]
        # The kernel: +1 on the interior points, -1 on the ring, each set normalised.
        ker = np.zeros((k, k), np.float32)
        ij = np.round(pim / step + k // 2).astype(int)
        ok = (ij >= 0).all(1) & (ij < k).all(1)
        n_in = len(self.inner)
        wts = np.where(np.arange(len(ij)) < n_in, 1.0 / max(ok[:n_in].sum(), 1),
                       -1.0 / max(ok[n_in:].sum(), 1))
        np.add.at(ker, (ij[ok, 1], ij[ok, 0]), wts[ok].astype(np.float32))
        score = cv2.filter2D(p, cv2.CV_32F, ker, borderType=cv2.BORDER_CONSTANT)
        hk = 0 if edges else k // 2
        valid = score[hk:score.shape[0] - hk, hk:score.shape[1] - hk]
        if valid.size == 0:
            return None
        _, best, _, loc = cv2.minMaxLoc(valid)
        centre = np.array([x0 + (loc[0] + hk + 0.5) * step - 0.5, y0 + (loc[1] + hk + 0.5) * step - 0.5])
        return centre, float(best)


def _grid(mask: np.ndarray, n: int) -> np.ndarray:
    ys, xs = np.nonzero(mask)
    step = max(1, int(np.sqrt(len(xs) / n)))
    keep = (xs % step == 0) & (ys % step == 0)
    return np.stack([xs[keep], ys[keep]], axis=1).astype(np.float64)


def color_points(hs: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """(K, 2) LK points from the colour distribution: pixels of ``mask`` whose (hue, saturation)
    (``hs`` (H, W, >=2), :func:`hs_image`) is rare in the surrounding ring (ratio of the inside
    and ring histograms), thinned to a grid (image px)."""
    ring = cv2.dilate(mask.astype(np.uint8), np.ones((15, 15), np.uint8)).astype(bool) & ~mask
    bins = 16
    idx = np.clip(((hs + 1.0) * 0.5 * bins).astype(int), 0, bins - 1)
    code = idx[..., 0] * bins + idx[..., 1]
    hin = np.bincount(code[mask], minlength=bins * bins) / max(mask.sum(), 1)
    hout = np.bincount(code[ring], minlength=bins * bins) / max(ring.sum(), 1)
    ratio = hin / (hin + hout + 1e-9)
    distinct = mask & (ratio[code] > 0.7)
    if distinct.sum() < 8:
        distinct = mask
    # The edges of the distinctive region carry the LK texture; keep a thin band plus a grid.
    edge = distinct & ~cv2.erode(distinct.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    return np.vstack([_grid(edge, 40), _grid(distinct, 20)])
