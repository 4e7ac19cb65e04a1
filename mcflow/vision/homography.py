"""Pure estimation maths of the camera step (paper Sec. 3, after Torr): Harris corners, pyramidal
Lucas-Kanade correspondences with a forward-backward check, a robust (MAGSAC/RANSAC) homography
and its Levenberg-Marquardt refinement.

All points are float32/float64 ``(N, 2)`` arrays of ``(x, y)`` pixels, origin top-left.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.optimize import least_squares

#: Lucas-Kanade window and pyramid depth (3 levels reach ~8x the half-window; faster motion is
#: caught by the seeds: the constant-velocity prediction or a phase-correlation shift).
LK_WIN = (15, 15)
LK_LEVELS = 3
_LK_CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 30, 0.01)
#: Forward-backward round-trip tolerance (px): a point that does not come back is dropped.
FB_PX = 0.7
#: Fewest correspondences (and inliers) for a homography worth keeping.
MIN_POINTS = 12
#: The least fraction of the frame the inliers of a homography must span (their convex hull).
MIN_COVER = 0.08
_MEAN_GREY = 110.0


@dataclass(frozen=True)
class Prepared:
    """One frame ready for matching: the gain-normalised grey image.

    (OpenCV 5's Python binding no longer takes a prebuilt pyramid in ``calcOpticalFlowPyrLK``,
    so the tracker builds it per call.)
    """

    grey: np.ndarray

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        return self.grey.shape[1], self.grey.shape[0]


def prepare(image: np.ndarray) -> Prepared:
    """Grey level, gain-normalised copy of an (H, W, 3) uint8 RGB (or (H, W) grey) frame.

    The global mean is brought to a fixed level: Lucas-Kanade minimises a plain SSD, so a
    lighting ramp between a keyframe and a later frame would otherwise bias the flow.
    """
    grey = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY) if image.ndim == 3 else np.asarray(image, np.uint8)
    mean = float(cv2.mean(grey)[0])
    if mean > 1.0:
        grey = cv2.convertScaleAbs(grey, alpha=_MEAN_GREY / mean)
    return Prepared(grey)


def harris_corners(grey: np.ndarray, max_corners: int = 1000, exclude: np.ndarray | None = None) -> np.ndarray:
    """Well-spread Harris corners of a grey image.

    Parameters
    ----------
    grey : (H, W) uint8.
    max_corners : upper bound on the count.
    exclude : (H, W) bool, True where no corner may be taken (moving features), or None.

    Returns
    -------
    (N, 2) float32 corner positions, image pixels.
    """
    h, w = grey.shape
    # Spacing so that max_corners could tile the frame: spreads the points over the whole view,
    # which conditions the homography far better than clusters on the strongest texture.
    spacing = max(4.0, 0.5 * np.sqrt(h * w / max(max_corners, 1)))
    mask = None
    if exclude is not None:
        mask = np.where(np.asarray(exclude, bool), 0, 255).astype(np.uint8)
    pts = cv2.goodFeaturesToTrack(grey, max_corners, 0.002, spacing, mask=mask, blockSize=5,
                                  useHarrisDetector=True, k=0.04)
    if pts is None:
        return np.zeros((0, 2), np.float32)
    return pts.reshape(-1, 2).astype(np.float32)


def track(a: Prepared, b: Prepared, pts: np.ndarray, guess: np.ndarray | None = None,
          fb_px: float = FB_PX) -> tuple[np.ndarray, np.ndarray]:
    """Track points of frame ``a`` into frame ``b`` (pyramidal LK), keeping those that come back
    to within ``fb_px`` when tracked back and land inside ``b``.

    Parameters
    ----------
    a, b : prepared frames.
    pts : (N, 2) float32 positions in ``a``.
    guess : (N, 2) initial positions in ``b`` (e.g. from a predicted homography), or None.
    fb_px : forward-backward tolerance in pixels.

    Returns
    -------
    (idx, dst) : (M,) int64 indices into ``pts`` of the kept points, and (M, 2) float32 their
        matches in ``b``.
    """
    pts = np.ascontiguousarray(pts, np.float32).reshape(-1, 1, 2)
    if len(pts) == 0:
        return np.zeros(0, np.int64), np.zeros((0, 2), np.float32)
    flags = 0
    nxt = None
    if guess is not None:
        nxt = np.ascontiguousarray(guess, np.float32).reshape(-1, 1, 2).copy()
        flags = cv2.OPTFLOW_USE_INITIAL_FLOW
    fwd, st1, _ = cv2.calcOpticalFlowPyrLK(a.grey, b.grey, pts, nxt, winSize=LK_WIN, maxLevel=LK_LEVELS,
                                           criteria=_LK_CRITERIA, flags=flags)
    back, st2, _ = cv2.calcOpticalFlowPyrLK(b.grey, a.grey, fwd, pts.copy(), winSize=LK_WIN,
                                            maxLevel=LK_LEVELS, criteria=_LK_CRITERIA,
                                            flags=cv2.OPTFLOW_USE_INITIAL_FLOW)
    w, h = b.size
    fwd2 = fwd.reshape(-1, 2)
    ok = (st1.ravel() == 1) & (st2.ravel() == 1)
    ok &= np.linalg.norm(back.reshape(-1, 2) - pts.reshape(-1, 2), axis=1) < fb_px
    ok &= (fwd2[:, 0] >= 0) & (fwd2[:, 0] <= w - 1) & (fwd2[:, 1] >= 0) & (fwd2[:, 1] <= h - 1)
    return np.flatnonzero(ok), fwd2[ok]


def project(h: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Apply a 3x3 homography to (N, 2) points; (N, 2) float64."""
    p = np.asarray(pts, np.float64).reshape(-1, 2)
    q = p @ h[:2, :2].T + h[:2, 2]
    return q / (p @ h[2, :2] + h[2, 2])[:, None]


def _normaliser(pts: np.ndarray) -> np.ndarray:
    """Hartley similarity: centroid to 0, mean distance sqrt(2). Keeps LM well conditioned."""
    c = pts.mean(axis=0)
    d = np.sqrt(((pts - c) ** 2).sum(axis=1)).mean()
    s = np.sqrt(2.0) / max(d, 1e-9)
    return np.array([[s, 0, -s * c[0]], [0, s, -s * c[1]], [0, 0, 1.0]])


def refine_lm(h: np.ndarray, src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """Levenberg-Marquardt refinement of ``h`` (src -> dst) on the one-sided transfer error.

    Minimises ``sum |project(h, src_i) - dst_i|^2`` over the 8 free entries (``h[2, 2] = 1``)
    with MINPACK's LM (``scipy.optimize.least_squares(method="lm")``) and an analytic Jacobian,
    in Hartley-normalised coordinates. ``dst`` should be the noisier side (the tracked points):
    then this is the maximum-likelihood estimate under Gaussian tracking noise.

    Returns the refined (3, 3) float64 homography, scaled so ``h[2, 2] = 1``; ``h`` itself if
    the refinement fails or does not lower the cost.
    """
    src = np.asarray(src, np.float64)
    dst = np.asarray(dst, np.float64)
    if len(src) < 5:
        return h
    ns, nd = _normaliser(src), _normaliser(dst)
    g = nd @ h @ np.linalg.inv(ns)
    if abs(g[2, 2]) < 1e-12:
        return h
    g = g / g[2, 2]
    x = src @ ns[:2, :2].T + ns[:2, 2]
    y = dst @ nd[:2, :2].T + nd[:2, 2]
    n = len(x)

    def parts(p):
        m = np.append(p, 1.0).reshape(3, 3)
        return x @ m[:2, :2].T + m[:2, 2], x @ m[2, :2] + 1.0

    def fun(p):
        num, den = parts(p)
        return (num / den[:, None] - y).ravel()

    def jac(p):
        num, den = parts(p)
        inv = 1.0 / den
        u, v = num[:, 0] * inv, num[:, 1] * inv
        xi, yi = x[:, 0] * inv, x[:, 1] * inv
        j = np.zeros((n, 2, 8))
        j[:, 0, 0], j[:, 0, 1], j[:, 0, 2] = xi, yi, inv
        j[:, 1, 3], j[:, 1, 4], j[:, 1, 5] = xi, yi, inv
        j[:, 0, 6], j[:, 0, 7] = -u * xi, -u * yi
        j[:, 1, 6], j[:, 1, 7] = -v * xi, -v * yi
        return j.reshape(2 * n, 8)

    p0 = g.ravel()[:8]
    r0 = fun(p0)
    try:
        res = least_squares(fun, p0, jac=jac, method="lm", xtol=1e-10, ftol=1e-10, max_nfev=100)
    except (ValueError, np.linalg.LinAlgError):
        return h
    if res.status <= 0 or not np.all(np.isfinite(res.x)) or 2.0 * res.cost > float(r0 @ r0):
        return h
    out = np.linalg.inv(nd) @ np.append(res.x, 1.0).reshape(3, 3) @ ns
    return out / out[2, 2]


def _well_posed(h: np.ndarray, pts: np.ndarray) -> bool:
    """A usable homography from a usable point set: finite, orientation-preserving, no wild
    scale, and points that span two dimensions (collinear points fix no homography)."""
    if not np.all(np.isfinite(h)) or abs(h[2, 2]) < 1e-12:
        return False
    a = h[:2, :2] / h[2, 2]
    det = float(np.linalg.det(a))
    if not 0.1 < det < 10.0:
        return False
    spread = np.linalg.eigvalsh(np.cov(np.asarray(pts, np.float64).T)) if len(pts) > 2 else np.zeros(2)
    return bool(spread[0] > 4.0)


def fit_homography(src: np.ndarray, dst: np.ndarray, ransac_px: float = 1.0, *,
                   frame_size: tuple[int, int] | None = None, min_cover: float = MIN_COVER
                   ) -> tuple[np.ndarray | None, np.ndarray, float]:
    """Robust homography src -> dst: MAGSAC++ (``cv2.USAC_MAGSAC``), then LM on the inliers.

    The inlier set is re-selected at ``ransac_px`` after each LM pass (twice at most), so the
    refinement can take in points the sampled model just missed.  A fit whose inliers cover
    less than ``min_cover`` of the frame (convex hull area over frame area) is refused: a
    homography from one small patch is unconstrained elsewhere, and on a bare wall the only
    texture is often the moving subject itself, which must not be taken for the camera.

    Parameters
    ----------
    src, dst : (N, 2) matching points; ``dst`` is the tracked (noisier) side.
    ransac_px : inlier threshold on the transfer error, pixels of ``dst``.
    frame_size : (width, height) of the frames, for the coverage test (None: no test).
    min_cover : the least inlier hull area, as a fraction of the frame.

    Returns
    -------
    (h, inliers, rms) : (3, 3) float64 with ``h[2, 2] = 1`` (None when there are too few points
        or the fit is degenerate), (N,) bool inlier mask, and the inlier RMS transfer error (px).
    """
    src = np.asarray(src, np.float64).reshape(-1, 2)
    dst = np.asarray(dst, np.float64).reshape(-1, 2)
    none = np.zeros(len(src), bool)
    if len(src) < MIN_POINTS:
        return None, none, 0.0
    h, mask = cv2.findHomography(src, dst, cv2.USAC_MAGSAC, ransac_px, maxIters=2000, confidence=0.999)
    if h is None or mask is None:
        return None, none, 0.0
    inl = mask.ravel().astype(bool)
    for _ in range(2):
        if inl.sum() < MIN_POINTS:
            return None, none, 0.0
        h = refine_lm(h, src[inl], dst[inl])
        err = np.linalg.norm(project(h, src) - dst, axis=1)
        new = err < ransac_px
        if np.array_equal(new, inl):
            break
        inl = new
    if inl.sum() < MIN_POINTS or not _well_posed(h, src[inl]):
        return None, none, 0.0
    if frame_size is not None:
        hull = cv2.convexHull(src[inl].astype(np.float32))
        if cv2.contourArea(hull) < min_cover * frame_size[0] * frame_size[1]:
            return None, none, 0.0
    err = np.linalg.norm(project(h, src[inl]) - dst[inl], axis=1)
    return h / h[2, 2], inl, float(np.sqrt(np.mean(err ** 2)))


def coarse_shift(a: Prepared, b: Prepared, factor: int = 4) -> np.ndarray:
    """A translation b -> a from phase correlation of the frames shrunk by ``factor``.

    A seed for the tracker when the motion between two frames is beyond the reach of the
    Lucas-Kanade pyramid (fast pans, whip-pans): (3, 3) float64.
    """
    w, h = a.size
    size = (max(8, w // factor), max(8, h // factor))
    sa = cv2.resize(a.grey, size, interpolation=cv2.INTER_AREA).astype(np.float32)
    sb = cv2.resize(b.grey, size, interpolation=cv2.INTER_AREA).astype(np.float32)
    win = cv2.createHanningWindow(size, cv2.CV_32F)
    (dx, dy), _ = cv2.phaseCorrelate(sa, sb, win)
    fx, fy = w / size[0], h / size[1]
    return np.array([[1.0, 0.0, -dx * fx], [0.0, 1.0, -dy * fy], [0.0, 0.0, 1.0]])
