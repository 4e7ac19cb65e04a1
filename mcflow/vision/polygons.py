"""Polygons in image pixels: area, rasterising, resampling, self-crossing, contours from masks,
and shrink-wrapping a rough outline onto its feature's edge (paper Sec. 3.1, ref. [14])."""

from __future__ import annotations

import math

import cv2
import numpy as np

__all__ = ["polygon_area", "polygon_mask", "resample_closed", "first_crossing", "simplify_contour",
           "largest_contour", "shrink_wrap"]

_SIMPLIFY_RANGE = (24, 64)


def polygon_area(polygon: np.ndarray) -> float:
    """Signed shoelace area of a closed (N, 2) polygon in px^2 (positive = clockwise on screen)."""
    p = np.asarray(polygon, np.float64).reshape(-1, 2)
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def polygon_mask(polygon: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Rasterise a closed polygon.

    Parameters
    ----------
    polygon : (N, 2) float, image pixels (pixel (row i, col j) has its centre at (j, i)).
    size : (width, height) of the output.

    Returns
    -------
    (height, width) bool, True at pixels whose centre is inside (or on) the polygon.
    """
    w, h = int(size[0]), int(size[1])
    out = np.zeros((h, w), np.uint8)
    p = np.asarray(polygon, np.float64).reshape(-1, 2)
    if len(p) >= 3 and np.isfinite(p).all():
        # 4 fractional bits: sub-pixel vertices rasterise where they are, not rounded to the grid.
        cv2.fillPoly(out, [np.round(p * 16).astype(np.int32)], 1, cv2.LINE_8, 4)
    return out.astype(bool)


def resample_closed(polygon: np.ndarray, n: int) -> np.ndarray:
    """``n`` points at regular arc length along a closed polygon, starting at its first vertex.

    Parameters
    ----------
    polygon : (N, 2) float, N >= 1.
    n : number of output points (>= 1).

    Returns
    -------
    (n, 2) float32 in the polygon's coordinates.
    """
    if n < 1:
        raise ValueError(f"resample_closed needs n >= 1, got {n}")
    p = np.asarray(polygon, np.float64).reshape(-1, 2)
    closed = np.vstack([p, p[:1]])
    seg = np.hypot(*np.diff(closed, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    if cum[-1] <= 0:
        return np.repeat(p[:1], n, axis=0).astype(np.float32)
    s = np.arange(n) * (cum[-1] / n)
    return np.stack([np.interp(s, cum, closed[:, 0]), np.interp(s, cum, closed[:, 1])], axis=1).astype(np.float32)


def first_crossing(polygon: np.ndarray) -> tuple[int, int] | None:
    """Indices ``(i, j)``, ``i < j``, of two non-adjacent edges (edge k runs from vertex k to k+1)
    that intersect or touch, the smallest such pair in ``(i, j)`` order; None for a simple polygon.

    Only edges whose bounding boxes overlap are compared (sort and sweep along x), so an outline
    of thousands of points is checked in well under a second.
    """
    p = np.asarray(polygon, np.float64).reshape(-1, 2)
    n = len(p)
    if n < 4:
        return None
    a, b = p, np.roll(p, -1, axis=0)
    eps = 1e-9 * max(1.0, float(np.abs(p).max())) ** 2
    lo, hi = np.minimum(a, b) - 2e-9, np.maximum(a, b) + 2e-9  # the touch test's slack, and some
    order = np.argsort(lo[:, 0], kind="stable")
    # Sorted by left end, edge order[k] can only meet order[k+1 .. ends[k]-1]: those starting before it ends.
    ends = np.searchsorted(lo[order, 0], hi[order, 0], side="right")
    counts = np.maximum(ends - np.arange(n) - 1, 0)
    best = None
    k0 = 0
    while k0 < n:  # in slices of about a million candidate pairs, to bound memory
        k1 = k0 + max(1, int(np.searchsorted(np.cumsum(counts[k0:]), 1 << 20, side="right")))
        ks = np.repeat(np.arange(k0, k1), counts[k0:k1])
        first = np.cumsum(counts[k0:k1]) - counts[k0:k1]
        ms = ks + 1 + np.arange(len(ks)) - np.repeat(first, counts[k0:k1])
        i, j = np.minimum(order[ks], order[ms]), np.maximum(order[ks], order[ms])
        keep = (j - i >= 2) & ~((i == 0) & (j == n - 1)) & (lo[i, 1] <= hi[j, 1]) & (lo[j, 1] <= hi[i, 1])
        i, j = i[keep], j[keep]
        hit = _edges_meet(a[i], b[i], a[j], b[j], eps)
        if hit.any():
            ij = min(zip(i[hit].tolist(), j[hit].tolist()))
            best = ij if best is None else min(best, ij)
        k0 = k1
    return best


def _edges_meet(ai, bi, aj, bj, eps: float) -> np.ndarray:
    """Per pair of segments ai-bi, aj-bj (each (P, 2)): whether they cross or touch."""
    def orient(o, q, r):  # twice the signed area of triangle o, q, r
        return (q[..., 0] - o[..., 0]) * (r[..., 1] - o[..., 1]) - (q[..., 1] - o[..., 1]) * (r[..., 0] - o[..., 0])

    def touches(o, q, r, d):  # r is collinear with o-q (d ~ 0) and within its bounding box
        lo, hi = np.minimum(o, q) - 1e-9, np.maximum(o, q) + 1e-9
        return (np.abs(d) <= eps) & np.all((lo <= r) & (r <= hi), axis=-1)

    d1, d2, d3, d4 = orient(aj, bj, ai), orient(aj, bj, bi), orient(ai, bi, aj), orient(ai, bi, bj)
    proper = (np.minimum(d1, d2) < -eps) & (np.maximum(d1, d2) > eps) \
        & (np.minimum(d3, d4) < -eps) & (np.maximum(d3, d4) > eps)
    return proper | touches(aj, bj, ai, d1) | touches(aj, bj, bi, d2) | touches(ai, bi, aj, d3) \
        | touches(ai, bi, bj, d4)


def simplify_contour(contour: np.ndarray, lo: int = _SIMPLIFY_RANGE[0], hi: int = _SIMPLIFY_RANGE[1]) -> np.ndarray:
    """Douglas-Peucker simplification of a closed contour to between ``lo`` and ``hi`` vertices
    (fewer when the contour itself has fewer), keeping it simple (non-self-crossing) if it was.

    Returns (M, 2) float32.
    """
    c = np.asarray(contour, np.float32).reshape(-1, 1, 2)
    if len(c) <= hi:
        return c.reshape(-1, 2).copy()
    # The vertex count falls as epsilon grows: bisect for the smallest epsilon giving <= hi.
    e_lo, e_hi = 0.0, max(1.0, 0.05 * cv2.arcLength(c, True))
    best = None
    for _ in range(24):
        mid = 0.5 * (e_lo + e_hi)
        approx = cv2.approxPolyDP(c, mid, True)
        if len(approx) <= hi:
            best, e_hi = approx, mid
        else:
            e_lo = mid
    if best is None or len(best) < min(lo, len(c)) or first_crossing(best.reshape(-1, 2)) is not None:
        best = resample_closed(c.reshape(-1, 2), hi)
    return best.reshape(-1, 2).astype(np.float32)


def largest_contour(mask: np.ndarray) -> np.ndarray | None:
    """External contour (K, 2) int32 of the largest connected region of a bool mask, or None."""
    m = np.ascontiguousarray(mask, np.uint8)
    if m.sum() >= 100:
        # A 3x3 opening drops one-pixel spurs whose contours would retrace themselves.
        opened = cv2.morphologyEx(m, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
        if opened.any():
            m = opened
    contours, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return None
    return max(contours, key=cv2.contourArea).reshape(-1, 2)


# ---------------------------------------------------------------------- validation


# ---------------------------------------------------------------------- shrink-wrap
_MAX_SHIFT = 0.05   # largest centroid move of a shrink-wrap, in equivalent diameters


_ROUGH = 1.3       # a polygon this many times the wrap's area was drawn round the feature, not on it


def _centroid(mask: np.ndarray) -> np.ndarray:
    ys, xs = np.nonzero(mask)
    return np.array([xs.mean(), ys.mean()])


def shrink_wrap(image: np.ndarray, polygon: np.ndarray, *, iterations: int = 4) -> np.ndarray:
    """Shrink-wrap a user polygon onto the feature's edge contour (the paper's ref. [14]).

    GrabCut is seeded by the polygon: pixels beyond a small margin outside it are background,
    the margin band probable background, the inside probable foreground, and an eroded core
    (the deeper half of the polygon's interior) foreground. Where the polygon was drawn round the
    feature (at least ``_ROUGH`` times the area GrabCut keeps), whatever GrabCut keeps on the
    polygon's rim is background that runs in across it; it is made background and GrabCut runs
    again, so the cut moves to the feature's edge. The largest foreground component's external
    contour, simplified, is the result.

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB, the frame the polygon was drawn in.
    polygon : (N, 2) float image pixels, a closed simple polygon drawn around the feature.
    iterations : GrabCut iterations.

    Returns
    -------
    (M, 2) float32 image pixels; the input polygon (as float32) when the result is degenerate
    (area under 20 % of the polygon's, more than 10 % of it outside the polygon, crossing
    itself, or its centroid more than 5 % of the polygon's equivalent diameter from the polygon's:
    a rough outline is drawn centred on its feature, and a wrap that moves the centre that far
    has cut a part of the feature off, e.g. limbs whose colour GrabCut gave to the background).
    """
    poly = np.asarray(polygon, np.float32).reshape(-1, 2)
    h, w = image.shape[:2]
    area = abs(polygon_area(poly))
    if area < 30:  # too small for colour models
        return poly.copy()
    margin = int(np.clip(round(0.04 * math.sqrt(area)), 2, 6))
    pad = margin + max(8, int(0.25 * math.sqrt(area)))
    x0, y0 = np.floor(poly.min(axis=0)).astype(int) - pad
    x1, y1 = np.ceil(poly.max(axis=0)).astype(int) + pad + 1
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, w), min(y1, h)
    if x1 - x0 < 4 or y1 - y0 < 4:
        return poly.copy()
    crop = np.ascontiguousarray(image[y0:y1, x0:x1, :3])
    local = poly - np.array([x0, y0], np.float32)
    inside = polygon_mask(local, (x1 - x0, y1 - y0))
    if inside.sum() < 30:
        return poly.copy()
    band = cv2.dilate(inside.astype(np.uint8), cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * margin + 1,) * 2))
    dist = cv2.distanceTransform(np.pad(inside, 1).astype(np.uint8), cv2.DIST_L2, 5)[1:-1, 1:-1]
    seed = np.full(inside.shape, cv2.GC_BGD, np.uint8)
    seed[band > 0] = cv2.GC_PR_BGD
    seed[inside] = cv2.GC_PR_FGD
    seed[dist > 0.5 * dist.max()] = cv2.GC_FGD
    bgd, fgd = np.zeros((1, 65), np.float64), np.zeros((1, 65), np.float64)
    # GrabCut's k-means starts from OpenCV's global RNG: seed it, or the outline (and the whole
    # track) would depend on whatever ran before in the process.
    cv2.setRNGSeed(0)
    try:
        cv2.grabCut(crop, seed, None, bgd, fgd, int(iterations), cv2.GC_INIT_WITH_MASK)
    except cv2.error:  # e.g. one class has too few distinct colours for its mixture model
        return poly.copy()
    fg = (seed == cv2.GC_FGD) | (seed == cv2.GC_PR_FGD)
    leak = fg & inside & ~cv2.erode(inside.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    if leak.any() and fg.sum() * _ROUGH <= inside.sum():
        # A polygon drawn round the feature does not touch it: what the wrap holds on the polygon's
        # rim is background running in across it (a patch whose colours resemble some of the
        # feature's). Made background there, the cut moves to the feature's own edge.
        seed[leak] = cv2.GC_BGD
        try:
            cv2.grabCut(crop, seed, None, bgd, fgd, int(iterations), cv2.GC_INIT_WITH_MASK)
        except cv2.error:
            return poly.copy()
        fg = (seed == cv2.GC_FGD) | (seed == cv2.GC_PR_FGD)
    contour = largest_contour(fg)
    if contour is None or len(contour) < 3:
        return poly.copy()
    result = simplify_contour(contour)
    got = polygon_mask(result, (x1 - x0, y1 - y0))
    n = int(got.sum())
    if n < 0.2 * inside.sum() or (got & ~inside).sum() > 0.1 * n or first_crossing(result) is not None:
        return poly.copy()
    shift = np.hypot(*(_centroid(got) - _centroid(inside)))
    if shift > _MAX_SHIFT * 2.0 * math.sqrt(inside.sum() / math.pi):
        return poly.copy()
    return (result + np.array([x0, y0], np.float32)).astype(np.float32)
