"""Evidence of which feature occludes which (paper Sec. 3.2).

"For each instance of feature occlusion we determine which interest points were occluded by
computing a difference image between tracked and original feature bitmaps. A containment test
is performed to determine if occluded points lie within the bounding contour of any other
tracked features; if this is true for exactly one feature, then the occlusion was caused by that
feature."

The bitmaps are compared in (S cos H, S sin H): hue is circular, and hue and saturation barely
change under a global lighting ramp.
"""

from __future__ import annotations

from collections import Counter

import cv2
import numpy as np

from .lcat_fit import hs_image
from .lcat import apply
from .polygons import polygon_mask
from .tracks import FeatureTrack

_GRID_POINTS = 300      # interior sample points per feature (about)
_BLUR_SIGMA = 1.0       # px: sub-pixel misregistration should not read as occlusion
_MIN_VALID = 0.5        # fraction of the points that must land inside frame t to judge it
_AUTO_FLOOR, _AUTO_CEIL, _AUTO_GAIN = 0.12, 0.45, 4.0
_CONTRAST = 0.25        # changed share under the occluder minus changed share elsewhere
# Reference samples around each point (px): the nearest in colour counts, so a tracking error of
# about a pixel on a finely textured feature is not taken for an occlusion.
_OFFSETS = np.array([(dx, dy) for dx in (-1.5, 0, 1.5) for dy in (-1.5, 0, 1.5)])


def occluded_points(ref_hs: np.ndarray, cur_hs: np.ndarray, threshold: float) -> np.ndarray:
    """Which sampled points changed colour: the difference image of the tracked feature bitmap
    against the original one, thresholded.

    Parameters
    ----------
    ref_hs : (K, 2) float ``(S cos H, S sin H)`` at K feature points in the reference frame, or
        (O, K, 2): each point sampled at O small offsets around it; the nearest of them counts,
        so that a misregistration of up to the offset radius does not read as occlusion.
    cur_hs : (K, 2) the same points in the current frame (NaN where a point is not observable).
    threshold : distance in the HS disc (0..2) above which a point counts as occluded.

    Returns
    -------
    (K,) bool; False where either sample is NaN.
    """
    d = _distance(ref_hs, cur_hs)
    return np.isfinite(d) & (d > threshold)


def _distance(ref_hs: np.ndarray, cur_hs: np.ndarray) -> np.ndarray:
    """(K,) HS distance of each current sample to the nearest of its reference samples; inf
    where it is unobservable (NaN samples)."""
    d = np.linalg.norm(np.asarray(cur_hs, np.float64) - np.asarray(ref_hs, np.float64), axis=-1)
    d = np.where(np.isnan(d), np.inf, d)
    return d.min(axis=0) if d.ndim == 2 else d


def _inside(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """(K,) bool: even-odd containment of points in a closed polygon (vectorised ray casting)."""
    p = np.asarray(points, np.float64).reshape(-1, 2)
    a = np.asarray(polygon, np.float64).reshape(-1, 2)
    b = np.roll(a, -1, axis=0)
    x, y = p[:, :1], p[:, 1:]
    straddle = (a[None, :, 1] > y) != (b[None, :, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = a[None, :, 0] + (y - a[None, :, 1]) * (b[None, :, 0] - a[None, :, 0]) / (b[None, :, 1] - a[None, :, 1])
    return (straddle & (x < xc)).sum(axis=1) % 2 == 1


def occluder_of(points: np.ndarray, contours: dict[str, np.ndarray], exclude: str, *,
                min_inside: float = 0.5) -> str | None:
    """The containment test: which other feature's contour holds the occluded points.

    Parameters
    ----------
    points : (M, 2) occluded points, image pixels of frame t.
    contours : name -> (N, 2) contour of every tracked feature at frame t, the same pixels.
    exclude : the occluded feature itself (never its own occluder).
    min_inside : a contour "contains" the points when at least this fraction lies inside it.

    Returns
    -------
    The name of the only other feature whose contour contains the points, or None when none
    does (an untracked occluder) or several do (ambiguous).
    """
    pts = np.asarray(points, np.float64).reshape(-1, 2)
    if len(pts) == 0:
        return None
    hits = [n for n, c in contours.items()
            if n != exclude and len(c) >= 3 and _inside(pts, c).mean() >= min_inside]
    return hits[0] if len(hits) == 1 else None


def _interior_grid(contour: np.ndarray) -> np.ndarray:
    """About ``_GRID_POINTS`` points on a regular grid inside a polygon, kept away from its edge."""
    c = np.asarray(contour, np.float64)
    lo, hi = np.floor(c.min(axis=0)) - 1, np.ceil(c.max(axis=0)) + 1
    size = (hi - lo + 1).astype(int)
    inside = polygon_mask(c - lo, (size[0], size[1]))
    if not inside.any():
        return c.mean(axis=0, keepdims=True)
    # Edge pixels mix feature and background; under tracking jitter they would flicker.
    dist = cv2.distanceTransform(np.pad(inside, 1).astype(np.uint8), cv2.DIST_L2, 3)[1:-1, 1:-1]
    core = dist > min(2.5, 0.5 * dist.max())  # >= ~1.8 px from the edge after rounding the grid
    step = max(1.0, np.sqrt(core.sum() / _GRID_POINTS))
    ys, xs = np.mgrid[0:size[1]:step, 0:size[0]:step]
    xs, ys = xs.ravel(), ys.ravel()
    keep = core[np.round(ys).astype(int).clip(0, size[1] - 1), np.round(xs).astype(int).clip(0, size[0] - 1)]
    pts = np.stack([xs[keep], ys[keep]], axis=1) + lo
    return pts if len(pts) else c.mean(axis=0, keepdims=True)


def _sample(frame_hs_of, pts: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Bilinear HS samples (K, 2) at image points; NaN outside the frame."""
    h, w = shape
    out = np.full((len(pts), 2), np.nan, np.float32)
    ok = (pts[:, 0] >= 0) & (pts[:, 0] <= w - 1) & (pts[:, 1] >= 0) & (pts[:, 1] <= h - 1)
    if not ok.any():
        return out
    q = pts[ok]
    x0, y0 = np.floor(q.min(axis=0)).astype(int) - 3
    x1, y1 = np.ceil(q.max(axis=0)).astype(int) + 4
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, w), min(y1, h)
    hs = frame_hs_of(x0, y0, x1, y1)
    mx = (q[:, 0] - x0).astype(np.float32).reshape(1, -1)
    my = (q[:, 1] - y0).astype(np.float32).reshape(1, -1)
    out[ok] = cv2.remap(hs, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE).reshape(-1, 2)
    return out


def _localised(points: np.ndarray, occ: np.ndarray, contour: np.ndarray) -> bool:
    """Whether the changed points concentrate inside the occluder's contour: the share of the
    feature's points there that changed must exceed the share elsewhere by ``_CONTRAST``. A
    misregistered textured feature changes everywhere alike; an occluded one only under the
    occluder."""
    inside = _inside(points, contour)
    p_in = occ[inside].mean() if inside.any() else 0.0
    p_out = occ[~inside].mean() if (~inside).any() else 0.0
    return bool(p_in - p_out >= _CONTRAST)


def _auto_threshold(diffs: np.ndarray, ref_frame: int) -> float:
    """Noise-adapted HS threshold: a multiple of the typical point difference of the feature
    (most points are unoccluded most of the time), within fixed bounds."""
    d = np.delete(diffs, ref_frame, axis=0)
    d = d[np.isfinite(d)]
    if d.size == 0:
        return _AUTO_FLOOR
    return float(np.clip(_AUTO_GAIN * np.median(d), _AUTO_FLOOR, _AUTO_CEIL))


def occlusion_evidence(frames, homographies: np.ndarray, tracks: dict[str, FeatureTrack], *,
                       threshold: float | None = None, min_fraction: float = 0.15,
                       progress=None) -> dict[tuple[str, str], int]:
    """Count, over the whole clip, how often each feature is seen occluding each other one.

    One streaming pass: each feature's interior points (a grid inside ``contour_ref``) are
    sampled in frame F (the reference bitmap) and, mapped by the track's LCAT and the camera,
    in every frame t. Where at least ``min_fraction`` of the observable points changed colour
    (an occlusion instance), the containment test against the other features' frame-t contours
    names the occluder (:func:`occluder_of`). The instance counts when the changed points are
    also localised there (a larger share changed under the occluder than elsewhere), which
    tells an occlusion from a textured feature tracked a pixel off. Each reference point is
    sampled at 3x3 offsets 1.5 px apart and the nearest colour counts, for the same reason.

    Parameters
    ----------
    frames : frame source: ``len(frames)`` and ``frames.get(t) -> (H, W, 3) uint8 RGB``.
    homographies : (T, 3, 3) frame-t image pixels -> reference (compensated) pixels.
    tracks : name -> :class:`FeatureTrack` (LCATs in compensated coordinates).
    threshold : HS-disc distance for an occluded point; None adapts it per feature to the
        noise of its own samples (4x the median difference, clamped to 0.12..0.45).
    min_fraction : fraction of points that must differ for an occlusion instance.
    progress : optional ``progress(total) -> bar`` with ``bar.update(n)`` and ``bar.close()``.

    Returns
    -------
    {(occluder, occluded): number of frames with that occlusion}; pairs never seen are absent.
    """
    n_frames = len(frames)
    names = list(tracks)
    if len(homographies) != n_frames:
        raise ValueError(f"{len(homographies)} homographies for {n_frames} frames; give one per frame")
    for n in names:
        if len(tracks[n]) != n_frames:
            raise ValueError(f"track {n!r} has {len(tracks[n])} frames but the clip has {n_frames}")
    hinv = np.linalg.inv(np.asarray(homographies, np.float64))
    grids = {n: _interior_grid(tracks[n].contour_ref) for n in names}
    samples = {n: np.full((n_frames, len(grids[n]), 2), np.nan, np.float32) for n in names}
    positions = {n: np.empty((n_frames, len(grids[n]), 2), np.float64) for n in names}
    refs: dict[str, np.ndarray] = {}
    bar = progress(n_frames) if progress is not None else None
    try:
        for t in range(n_frames):
            img = frames.get(t)
            cache: dict = {}

            def hs_of(x0, y0, x1, y1, img=img, cache=cache):
                key = (x0, y0, x1, y1)
                if key not in cache:
                    roi = cv2.GaussianBlur(hs_image(img[y0:y1, x0:x1], 0.0), (0, 0), _BLUR_SIGMA)
                    cache[key] = roi
                return cache[key]

            for n in names:
                # Frame-F compensated points -> frame-t compensated (LCAT) -> frame-t image (camera).
                pts = apply(hinv[t] @ tracks[n].matrix(t), grids[n])
                positions[n][t] = pts
                samples[n][t] = _sample(hs_of, pts, img.shape[:2])
                if t == tracks[n].frame:
                    refs[n] = np.stack([_sample(hs_of, pts + o, img.shape[:2]) for o in _OFFSETS])
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()

    counts: Counter = Counter()
    for n in names:
        f = int(tracks[n].frame)
        if n not in refs:
            raise ValueError(f"track {n!r} was outlined in frame {f}, outside the {n_frames}-frame clip")
        diffs = np.stack([_distance(refs[n], samples[n][t]) for t in range(n_frames)])  # inf: unobservable
        thr = _auto_threshold(diffs, f) if threshold is None else float(threshold)
        for t in range(n_frames):
            if t == f or tracks[n].lost[t]:
                continue   # a lost feature's pose is a guess: what sits there says nothing of it
            valid = np.isfinite(diffs[t])
            if valid.sum() < max(3, _MIN_VALID * len(valid)):
                continue
            occ = valid & (diffs[t] > thr)  # = occluded_points(refs[n], samples[n][t], thr)
            if occ.sum() < min_fraction * valid.sum():
                continue
            contours = {m: tracks[m].contour(t, homographies[t]) for m in names
                        if m != n and not tracks[m].lost[t]}
            who = occluder_of(positions[n][t][occ], contours, exclude=n)
            if who is not None and _localised(positions[n][t][valid], occ[valid], contours[who]):
                counts[(who, n)] += 1
    return dict(counts)
