"""Fitting one frame's LCAT: RANSAC over point correspondences, then Levenberg-Marquardt on Eq. (2).

Eq. (2) of the paper is the mean, over the feature's points ``x_i`` (frame-F compensated
coordinates), of ``|I_t(M x_i) - I_F(x_i)|^2`` with ``I`` the hue and saturation of a point,
bilinearly sampled. Hue is an angle, so ``I`` here is the vector ``(S cos H, S sin H)``
(:func:`hs_image`): differences are then taken on the colour wheel, and a grey pixel, whose hue
is arbitrary, sits at the origin instead of contributing noise. ``I_t`` is sampled in frame t's
own pixels, at ``H_t^-1 (M x_i)``: no compensated frame is ever rendered.

The refinement minimises the photometric term together with the RANSAC inliers' reprojection
error under a robust loss: the photometric term pins the feature's appearance to frame F (no
drift), the correspondence term keeps a flat-coloured feature from sliding onto a similar
background, and the robust loss lets partly occluded points go.

The LCAT is parametrised about the feature's reference centre ``c`` as ``q = (log s, theta, cx,
cy)`` (:func:`mcflow.vision.lcat.to_centered`), which decouples rotation from translation.
"""

from __future__ import annotations

import cv2
import numpy as np

from .lcat import apply, from_centered, lcat_matrix, lcat_params, to_centered

# Value floor added to max(R, G, B) before dividing, in 8-bit levels: saturation of near-black
# pixels is pure noise, this damps it at the price of a 3% luminance dependence at V = 100.
_V_FLOOR = 8.0
_SQ3_2 = np.sqrt(3.0) / 2.0
# Robust-loss scales: photometric residuals are in I units (saturation-like, in [0, 1]), the
# correspondence residuals in compensated pixels.
SIGMA_I = 0.06
SIGMA_X = 1.0
# LM stops once a step is below this in (log s, theta, cx px, cy px).
_STEP_TOL = np.array([1e-4, 1e-4, 1e-2, 1e-2])
# Largest LM step per iteration: a trust limit, not a constraint (8 iterations may go further).
_STEP_MAX = np.array([0.1, 0.2, 10.0, 10.0])


def hs_image(rgb: np.ndarray, blur: float = 1.0) -> np.ndarray:
    """Hue/saturation vector image ``(S cos H, S sin H)``.

    Parameters
    ----------
    rgb : (H, W, 3) uint8 RGB.
    blur : Gaussian sigma in pixels applied to the result (0: none); smooths sensor noise and
        makes the bilinear derivatives of :func:`sample` usable for Gauss-Newton steps.

    Returns
    -------
    (H, W, 2) float32. Hue is the circular (opponent-axis) hue ``atan2(sqrt(3)/2 (G - B),
    R - (G + B)/2)`` and saturation is chroma over value, so a global gain on RGB (a lighting
    change) leaves ``I`` unchanged up to the small value floor; pure red is (1, 0).
    """
    f = rgb.astype(np.float32)
    r, g, b = f[..., 0], f[..., 1], f[..., 2]
    inv = 1.0 / (np.maximum(np.maximum(r, g), b) + _V_FLOOR)
    out = np.empty(rgb.shape[:2] + (2,), np.float32)
    out[..., 0] = (r - 0.5 * (g + b)) * inv
    out[..., 1] = (_SQ3_2 * (g - b)) * inv
    if blur > 0:
        out = cv2.GaussianBlur(out, (0, 0), blur)
    return out


# Weight and scale of the contrast channel of :func:`appearance_image`.
CONTRAST_WEIGHT = 0.25
CONTRAST_SIGMA = 8.0


def appearance_image(rgb: np.ndarray, blur: float = 1.0) -> np.ndarray:
    """What the tracker compares: :func:`hs_image` plus a gain-invariant luminance contrast.

    Hue and saturation alone cannot tell a white or grey feature from a grey background (a
    white ball on shaded grass, a grey car on tarmac): both sit near the origin of the colour
    wheel. The third channel is ``CONTRAST_WEIGHT (ln(V + 8) - G(ln(V + 8)))``, the log value
    minus its Gaussian average over ``CONTRAST_SIGMA`` px: a global gain adds a constant to the
    log and cancels, so the lighting invariance of Eq. (2) is kept while light-on-dark structure
    counts. Computed on a crop, it differs from the whole frame's only within ~2 sigma of the
    crop border.

    Parameters
    ----------
    rgb : (H, W, 3) uint8 RGB (a frame or a crop of one).
    blur : Gaussian sigma (px) applied to all three channels.

    Returns
    -------
    (H, W, 3) float32: ``(S cos H, S sin H, contrast)``.
    """
    hs = hs_image(rgb, 0.0)
    # cv2.max of the channels: ndarray.max(axis=2) is a slow strided reduction.
    v = np.log(cv2.max(cv2.max(rgb[..., 0], rgb[..., 1]), rgb[..., 2]).astype(np.float32) + _V_FLOOR)
    c = CONTRAST_WEIGHT * (v - cv2.GaussianBlur(v, (0, 0), CONTRAST_SIGMA))
    out = np.dstack([hs, c])
    if blur > 0:
        out = cv2.GaussianBlur(out, (0, 0), blur)
    return out


def sample(img: np.ndarray, pts: np.ndarray, origin=(0, 0), grad: bool = False):
    """Bilinear samples of ``img`` at ``pts`` (and their exact bilinear derivatives).

    Parameters
    ----------
    img : (h, w, C) float32, a crop whose pixel (0, 0) is image pixel ``origin`` (x, y).
    pts : (N, 2) image pixel coordinates (x, y).
    grad : also return d/dx and d/dy of the bilinear interpolant.

    Returns
    -------
    vals : (N, C) float32 (0 where invalid).
    valid : (N,) bool, the point lies inside the crop (points outside are not sampled).
    gx, gy : (N, C) float32, only when ``grad``.
    """
    h, w = img.shape[:2]
    x = np.asarray(pts[:, 0], np.float64) - origin[0]
    y = np.asarray(pts[:, 1], np.float64) - origin[1]
    valid = (x >= 0) & (y >= 0) & (x <= w - 1) & (y <= h - 1)
    x, y = np.where(valid, x, 0.0), np.where(valid, y, 0.0)
    x0 = np.clip(np.floor(x), 0, max(w - 2, 0)).astype(np.intp)
    y0 = np.clip(np.floor(y), 0, max(h - 2, 0)).astype(np.intp)
    fx = np.clip(x - x0, 0.0, 1.0)[:, None].astype(np.float32)
    fy = np.clip(y - y0, 0.0, 1.0)[:, None].astype(np.float32)
    # Gathers from the flattened image (np.take) cost a third of 2-D fancy indexing.
    flat = img.reshape(h * w, -1)
    i00 = y0 * w + x0
    i01 = i00 + (x0 + 1 < w)
    i10 = i00 + w * (y0 + 1 < h)
    i11 = i10 + (x0 + 1 < w)
    i00, i01, i10, i11 = (np.take(flat, i, axis=0) for i in (i00, i01, i10, i11))
    top = i00 + fx * (i01 - i00)
    bot = i10 + fx * (i11 - i10)
    vals = top + fy * (bot - top)
    vals[~valid] = 0.0
    if not grad:
        return vals, valid
    gx = (1 - fy) * (i01 - i00) + fy * (i11 - i10)
    gy = bot - top
    gx[~valid] = 0.0
    gy[~valid] = 0.0
    return vals, valid, gx, gy


def ransac_lcat(src: np.ndarray, dst: np.ndarray, threshold: float = 2.0):
    """RANSAC estimate of the LCAT mapping ``src`` (N, 2) onto ``dst`` (N, 2).

    Returns ``(M, inliers)``: the (3, 3) LCAT (None when fewer than 3 points or no consensus)
    and an (N,) bool inlier mask. ``threshold`` is the reprojection tolerance in pixels.
    """
    n = len(src)
    if n < 3:
        return None, np.zeros(n, bool)
    m, inl = cv2.estimateAffinePartial2D(np.asarray(src, np.float32), np.asarray(dst, np.float32),
                                         method=cv2.RANSAC, ransacReprojThreshold=threshold,
                                         maxIters=500, confidence=0.995, refineIters=10)
    if m is None:
        return None, np.zeros(n, bool)
    return np.vstack([m, [0.0, 0.0, 1.0]]), inl.ravel().astype(bool)


def homography_jacobian(hinv: np.ndarray, q: np.ndarray):
    """Image points ``hinv(q)`` (N, 2) and their (N, 2, 2) Jacobian d p / d q."""
    w = q @ hinv[2, :2] + hinv[2, 2]
    p = (q @ hinv[:2, :2].T + hinv[:2, 2]) / w[:, None]
    jac = (hinv[None, :2, :2] - p[:, :, None] * hinv[None, 2, None, :2]) / w[:, None, None]
    return p, jac


class FeatureModel:
    """What Eq. (2) compares against: a feature's points and their frame-F colours.

    Parameters
    ----------
    points : (N, 2) frame-F compensated coordinates of the feature's interior points.
    values : (N, 2) their ``I_F`` (:func:`hs_image`).
    center : (2,) the reference centre the LCAT is parametrised about.
    e_occ : energy a point contributes when it cannot be sampled (outside the image): the
        energy of a replaced feature, see the tracker.
    """

    def __init__(self, points, values, center, e_occ: float):
        self.points = np.asarray(points, np.float64)
        self.values = np.asarray(values, np.float32)
        self.center = np.asarray(center, np.float64)
        self.e_occ = float(e_occ)

    def _geometry(self, q):
        s, th = np.exp(q[0]), q[1]
        c, sn = np.cos(th) * s, np.sin(th) * s
        d = self.points - self.center
        rel = np.stack([c * d[:, 0] - sn * d[:, 1], sn * d[:, 0] + c * d[:, 1]], axis=1)
        return rel + q[2:4], rel

    def energy(self, q, img, origin, hinv) -> tuple[float, float]:
        """Eq. (2): ``(E, inside)``, the mean squared colour difference of the feature's points
        mapped by the centred parameters ``q`` into the frame crop ``img``, and the fraction of
        points that could be sampled (the rest count ``e_occ`` each)."""
        comp, _ = self._geometry(np.asarray(q, np.float64))
        vals, valid = sample(img, apply(hinv, comp), origin)
        d2 = ((vals - self.values) ** 2).sum(axis=1)
        e = (d2[valid].sum() + self.e_occ * (~valid).sum()) / max(len(d2), 1)
        return float(e), float(valid.mean()) if len(valid) else 0.0

    def refine(self, q0, img, origin, hinv, corr_src=None, corr_dst=None, max_iter: int = 8,
               free=(True, True, True, True), extra=None):
        """Levenberg-Marquardt-type refinement of ``q0`` (centred parameters) on Eq. (2).

        Parameters
        ----------
        img, origin : the frame-t :func:`hs_image` crop and the image position of its pixel (0, 0).
        hinv : (3, 3) frame-t compensated -> image pixels (the inverse camera homography).
        corr_src, corr_dst : optional (K, 2) correspondences (frame-F compensated -> frame-t
            compensated), e.g. the RANSAC inliers.
        free : which of the four parameters may move.
        extra : optional ``f(q) -> (r (K,), J (K, 4))``, further scaled residuals minimised
            together with Eq. (2) (the tracker's colour-posterior term).

        Returns
        -------
        (4,) refined centred parameters (:func:`levenberg_marquardt`).
        """
        has_corr = corr_src is not None and len(corr_src) > 0
        free_mask = np.asarray(free, bool)
        if has_corr:
            cs = np.asarray(corr_src, np.float64) - self.center
            cd = np.asarray(corr_dst, np.float64)
        def evaluate(q):
            comp, rel = self._geometry(q)
            p, dpdq = homography_jacobian(hinv, comp)
            vals, valid, gx, gy = sample(img, p, origin, grad=True)
            res = (vals - self.values) * valid[:, None] / SIGMA_I                 # (N, 2)
            # d I / d comp (N, C) per compensated axis: the image gradient through the homography
            gx, gy = gx / SIGMA_I, gy / SIGMA_I
            g0 = gx * dpdq[:, None, 0, 0] + gy * dpdq[:, None, 1, 0]
            g1 = gx * dpdq[:, None, 0, 1] + gy * dpdq[:, None, 1, 1]
            # d comp / d q is [rel, rot90(rel), e_x, e_y] (scale, angle, u, v): written out, not einsum
            rx, ry = rel[:, None, 0], rel[:, None, 1]
            jac = np.stack([g0 * rx + g1 * ry, g1 * rx - g0 * ry, g0, g1], axis=2).reshape(-1, 4)
            r = [res.ravel()]
            js = [jac]
            if has_corr:
                s, th = np.exp(q[0]), q[1]
                c, sn = np.cos(th) * s, np.sin(th) * s
                crel = np.stack([c * cs[:, 0] - sn * cs[:, 1], sn * cs[:, 0] + c * cs[:, 1]], axis=1)
                r.append(((crel + q[2:4] - cd) / SIGMA_X).ravel())
                jc = np.zeros((len(cs), 2, 4))
                jc[:, :, 0] = crel
                jc[:, 0, 1], jc[:, 1, 1] = -crel[:, 1], crel[:, 0]
                jc[:, 0, 2] = jc[:, 1, 3] = 1.0
                js.append((jc / SIGMA_X).reshape(-1, 4))
            if extra is not None:
                r_x, j_x = extra(q)
                r.append(r_x)
                js.append(j_x)
            jac = np.concatenate(js)
            jac[:, ~free_mask] = 0.0
            return np.concatenate(r), jac

        return levenberg_marquardt(lambda q: evaluate(q), np.asarray(q0, np.float64), max_iter)


def levenberg_marquardt(fun, q0: np.ndarray, max_iter: int = 8) -> np.ndarray:
    """Levenberg-Marquardt on a Cauchy-robust least-squares cost.

    ``fun(q) -> (r (M,), J (M, 4))`` with residuals already divided by their scale; the cost is
    ``sum log(1 + r^2)``, minimised by Gauss-Newton steps on the iteratively reweighted problem
    (weights ``1 / (1 + r^2)``) damped by Marquardt's ``mu diag(J^T W J)``. Hand-written rather
    than ``scipy.optimize.least_squares``: with four parameters the normal equations are 4x4,
    and scipy's per-call overhead was most of the tracker's time. Returns ``q0`` if the result
    is not finite or the scale jumped implausibly (> 0.5 in log s).
    """
    q = q0.copy()
    r, jac = fun(q)
    cost = float(np.log1p(r * r).sum())
    mu = 1e-3
    for _ in range(max_iter):
        w = 1.0 / (1.0 + r * r)
        a = jac.T @ (jac * w[:, None])
        g = jac.T @ (w * r)
        improved = False
        for _ in range(6):
            try:
                step = np.linalg.solve(a + mu * np.diag(np.diag(a) + 1e-12), -g)
            except np.linalg.LinAlgError:
                break
            # An ill-conditioned system (few valid points) must not throw the pose away.
            step = step * min(1.0, float(np.min(_STEP_MAX / (np.abs(step) + 1e-300))))
            r2, j2 = fun(q + step)
            c2 = float(np.log1p(r2 * r2).sum())
            if not np.isfinite(c2):
                mu *= 4.0
                continue
            if c2 < cost:
                q, r, jac, cost, improved = q + step, r2, j2, c2, True
                mu = max(mu / 3.0, 1e-7)
                break
            mu *= 4.0
        if not improved or np.all(np.abs(step) < _STEP_TOL):
            break
    if not np.all(np.isfinite(q)) or abs(q[0] - q0[0]) > 0.5:
        return q0
    return q


def lcat_to_centered(m: np.ndarray, center) -> np.ndarray:
    """Centred parameters (log s, theta, cx, cy) of a 3x3 LCAT matrix about ``center``."""
    return to_centered(lcat_params(m), center)


def centered_matrix(q, center) -> np.ndarray:
    """(3, 3) LCAT matrix of centred parameters ``q`` about ``center``."""
    return lcat_matrix(*from_centered(q, center))
