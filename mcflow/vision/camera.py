"""Camera motion compensation (paper Sec. 3): one homography per frame to a reference frame.

Harris corners of one frame are tracked into the next with pyramidal Lucas-Kanade (forward-backward
checked); MAGSAC++ gives the initial homography and Levenberg-Marquardt refines it on the inliers
(:mod:`mcflow.vision.homography`). Chaining pairwise estimates over a long clip adds their errors
up (a random walk plus any bias), so each frame is also matched straight against a *keyframe*
(initially the first frame), warped into frame t by the predicted homography so Lucas-Kanade
sees no zoom or roll; a new keyframe is taken only when too few keyframe corners are still
matched. While the keyframe's view overlaps, frame t's homography is thus one estimate away from
the reference, not t of them. Where the keyframe match fails, the pairwise (t-1, t) estimate is
chained on, seeded by a constant-velocity guess, then rest, then a phase-correlation shift.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from .homography import (
    LK_WIN,
    MIN_POINTS,
    Prepared,
    coarse_shift,
    fit_homography,
    harris_corners,
    prepare,
    project,
    track,
)

#: Promote a new keyframe once fewer than this fraction of its corners are inliers ...
KEY_KEEP = 0.5
#: ... and stop trusting the keyframe match (fall back to the pair) below this fraction.
KEY_MIN = 0.2
_YELLOW = (255, 255, 0)


@dataclass(frozen=True)
class CameraResult:
    """Per-frame camera homographies of a clip of ``T`` frames.

    Attributes
    ----------
    homographies : (T, 3, 3) float64
        ``homographies[t]`` maps frame-t image pixels to reference-frame pixels ("compensated
        coordinates"); identity at ``reference``.
    rms : (T,) float64
        Inlier RMS transfer error (px) of the pair (t-1, t): of the pair homography
        ``inv(H_{t-1}) @ H_t`` on the correspondences between the two frames (the keyframe's
        corners as tracked into both, or the pairwise fit's own points where the keyframe match
        fell through); 0 at t = 0 and where that pair failed.
    inliers : (T,) int64
        Inlier count (within ``ransac_px``) of that pair; 0 at t = 0 and where the pair failed
        (too few points or a degenerate fit), which is the failure flag.
    reference : int
        The reference frame.
    """

    homographies: np.ndarray
    rms: np.ndarray
    inliers: np.ndarray
    reference: int

    def __len__(self) -> int:
        return len(self.homographies)


def _mask(m, shape) -> np.ndarray | None:
    if m is None:
        return None
    m = np.asarray(m, bool)
    if m.shape != shape:
        raise ValueError(f"exclude mask has shape {m.shape}, expected {shape}")
    return m


@dataclass
class _Match:
    """A homography b -> a with the correspondences behind it."""

    h: np.ndarray | None
    inliers: int = 0
    rms: float = 0.0
    idx: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))  # inliers: indices into a's corners
    pos: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))       # their tracked positions in b


def _match(a: Prepared, b: Prepared, pts: np.ndarray, *, b_to_a: np.ndarray | None = None,
           warp: bool = False, exclude_b: np.ndarray | None = None, ransac_px: float = 1.0) -> _Match:
    """Homography b -> a from corners ``pts`` of ``a`` tracked into ``b``.

    ``b_to_a`` (a predicted b -> a homography) seeds the tracker, so a distant keyframe locks as
    easily as the previous frame. With ``warp``, ``a`` itself is first warped into ``b``'s grid by
    the prediction and the corners are tracked from there: Lucas-Kanade assumes a translated
    window, and a keyframe some way back is seen zoomed, rolled and foreshortened, which would
    bias the match. The fit runs a -> b, where the tracked (noisy) points live, and is inverted;
    the RMS is in pixels of ``b``.
    """
    idx = np.arange(len(pts))
    src_img, start, guess = a, pts, None
    if b_to_a is not None and len(pts):
        a_to_b = np.linalg.inv(b_to_a)
        guess = project(a_to_b, pts).astype(np.float32)
        w, h = b.size
        r = 0 if not warp else LK_WIN[0] // 2
        inside = (guess[:, 0] >= r) & (guess[:, 0] <= w - 1 - r) & (guess[:, 1] >= r) & (guess[:, 1] <= h - 1 - r)
        if warp:  # the window must also lie inside a, or it samples the replicated border
            inside &= (pts[:, 0] >= r) & (pts[:, 0] <= w - 1 - r) & (pts[:, 1] >= r) & (pts[:, 1] <= h - 1 - r)
        idx, guess = idx[inside], guess[inside]
        if warp:
            src_img = Prepared(cv2.warpPerspective(a.grey, a_to_b, (w, h), flags=cv2.INTER_LINEAR,
                                                   borderMode=cv2.BORDER_REPLICATE))
            start, guess = guess, None
    if start is pts:
        start = pts[idx]
    kept, dst = track(src_img, b, start, guess)
    idx = idx[kept]
    if exclude_b is not None and len(dst):
        xi = np.clip(np.rint(dst[:, 0]).astype(int), 0, exclude_b.shape[1] - 1)
        yi = np.clip(np.rint(dst[:, 1]).astype(int), 0, exclude_b.shape[0] - 1)
        keep = ~exclude_b[yi, xi]
        idx, dst = idx[keep], dst[keep]
    g, inl, rms = fit_homography(pts[idx], dst, ransac_px, frame_size=b.size)
    if g is None:
        return _Match(None)
    h = np.linalg.inv(g)
    return _Match(h / h[2, 2], int(inl.sum()), rms, idx[inl], dst[inl].astype(np.float64))


def _pair_stats(pair: np.ndarray, prev_idx: np.ndarray, prev_pos: np.ndarray, m: _Match,
                ransac_px: float) -> tuple[int, float]:
    """Inliers and RMS (px of frame t-1) of the pair homography ``pair`` (t -> t-1) on the
    keyframe corners matched in both frames: adjacent-frame correspondences at no extra cost."""
    _, ia, ib = np.intersect1d(prev_idx, m.idx, assume_unique=True, return_indices=True)
    if len(ia) < MIN_POINTS:
        return 0, 0.0
    err = np.linalg.norm(project(pair, m.pos[ib]) - prev_pos[ia], axis=1)
    ok = err < ransac_px
    if ok.sum() < MIN_POINTS:
        return 0, 0.0
    return int(ok.sum()), float(np.sqrt(np.mean(err[ok] ** 2)))


def _robust_pair(a: Prepared, b: Prepared, pts: np.ndarray, guess: np.ndarray | None,
                 exclude_b: np.ndarray | None, ransac_px: float) -> _Match:
    """Pairwise match b -> a, seeded in turn by ``guess`` (if any), by rest, and by a
    phase-correlation shift; the first seed that yields a fit with many inliers wins."""
    best = _Match(None)
    for seed in (guess, np.eye(3), "shift"):
        if seed is None:
            continue
        if isinstance(seed, str):
            seed = coarse_shift(a, b)
        m = _match(a, b, pts, b_to_a=seed, exclude_b=exclude_b, ransac_px=ransac_px)
        if m.inliers > best.inliers:
            best = m
        if best.inliers >= max(4 * MIN_POINTS, len(pts) // 4):
            break
    return best


def pair_homography(prev: np.ndarray, cur: np.ndarray, *, exclude: np.ndarray | None = None,
                    max_corners: int = 1000, ransac_px: float = 1.0) -> tuple[np.ndarray, int, float]:
    """Homography between two frames of a clip.

    Parameters
    ----------
    prev, cur : (H, W, 3) uint8 RGB (or (H, W) grey) frames.
    exclude : (H, W) bool, True on pixels of ``prev`` to ignore (moving features); points
        tracked into ``cur`` are not checked against it.
    max_corners : most Harris corners taken in ``prev``.
    ransac_px : inlier threshold (px) of the robust fit and the LM re-selection.

    Returns
    -------
    (h, inliers, rms) : (3, 3) float64 mapping ``cur`` pixels to ``prev`` pixels, the inlier
        count and the inlier RMS transfer error (px). When there are too few points or the fit
        is degenerate: the identity, 0 and 0.0.
    """
    a, b = prepare(np.asarray(prev)), prepare(np.asarray(cur))
    if a.grey.shape != b.grey.shape:
        raise ValueError(f"frames differ in size: {a.grey.shape} vs {b.grey.shape}")
    pts = harris_corners(a.grey, max_corners, _mask(exclude, a.grey.shape))
    m = _robust_pair(a, b, pts, None, None, ransac_px)
    if m.h is None:
        return np.eye(3), 0, 0.0
    return m.h, m.inliers, m.rms


def estimate_camera(frames, *, reference: int = 0, exclude=None, progress=None, max_corners: int = 1000,
                    ransac_px: float = 1.0, keyframes: bool = True) -> CameraResult:
    """Camera homographies of a whole clip, streamed frame by frame.

    Parameters
    ----------
    frames : a frame source (``len(frames)``, ``frames.get(t) -> (H, W, 3) uint8 RGB``), read once
        in order; at most three prepared frames (previous, current, keyframe) are held.
    reference : the frame whose pixel grid is the compensated coordinate system.
    exclude : None, or a callable ``t -> (H, W) bool mask or None``; True marks pixels of moving
        features, whose corners must not vote for the camera.
    progress : optional ``progress(total) -> bar`` with ``bar.update(n)`` and ``bar.close()``.
    max_corners, ransac_px : as in :func:`pair_homography`.
    keyframes : match each frame against the current keyframe too (limits drift). False chains
        the pairwise estimates only.

    Returns
    -------
    CameraResult

    Notes
    -----
    The pass runs forward from frame 0 (a video is cheap to read in order only) and gives every
    frame's homography to frame 0; they are then re-based on ``reference``:
    ``H_t = inv(G_ref) @ G_t``. Where both the pair and the keyframe match fail (a blank frame),
    the previous homography is held and that frame never becomes a keyframe.
    """
    n = len(frames)
    if n < 1:
        raise ValueError("estimate_camera needs at least one frame")
    if not 0 <= reference < n:
        raise ValueError(f"reference frame {reference} out of range for a {n}-frame clip")
    to0 = np.tile(np.eye(3), (n, 1, 1))
    rms = np.zeros(n)
    inliers = np.zeros(n, np.int64)
    bar = progress(n) if progress is not None else None

    def load(t):
        p = prepare(np.asarray(frames.get(t)))
        ex = _mask(exclude(t), p.grey.shape) if exclude is not None else None
        return p, ex

    def corners(p, ex):
        return harris_corners(p.grey, max_corners, ex)

    prev, prev_ex = load(0)
    prev_pts = corners(prev, prev_ex)
    key, key_t, key_pts = prev, 0, prev_pts
    # Where the keyframe's inlier corners were found in the previous frame (for the pair's stats).
    prev_idx, prev_pos = np.arange(len(key_pts)), key_pts.astype(np.float64)
    if bar is not None:
        bar.update(1)
    for t in range(1, n):
        cur, cur_ex = load(t)
        if cur.grey.shape != prev.grey.shape:
            raise ValueError(f"frame {t} is {cur.grey.shape}, frame {t - 1} was {prev.grey.shape}")
        # Constant-velocity guess (frame t -> t-1) seeds the tracker.
        vel = np.linalg.inv(to0[t - 2]) @ to0[t - 1] if t >= 2 else np.eye(3)
        m = None
        if keyframes:
            m = _match(key, cur, key_pts, b_to_a=np.linalg.inv(to0[key_t]) @ to0[t - 1] @ vel, warp=True,
                       exclude_b=cur_ex, ransac_px=ransac_px)
            if m.h is None or m.inliers < max(MIN_POINTS, KEY_MIN * len(key_pts)):
                m = None
        if m is not None:
            to0[t] = to0[key_t] @ m.h
            inliers[t], rms[t] = _pair_stats(np.linalg.inv(to0[t - 1]) @ to0[t], prev_idx, prev_pos, m, ransac_px)
            new_key = m.inliers < KEY_KEEP * len(key_pts)
        else:
            if prev_pts is None:
                prev_pts = corners(prev, prev_ex)
            pm = _robust_pair(prev, cur, prev_pts, vel, cur_ex, ransac_px)
            to0[t] = to0[t - 1] @ pm.h if pm.h is not None else to0[t - 1]
            inliers[t], rms[t] = pm.inliers, pm.rms
            new_key = keyframes and pm.h is not None
        to0[t] /= to0[t, 2, 2]
        cur_pts = corners(cur, cur_ex) if new_key or not keyframes else None
        if new_key and len(cur_pts) >= 4 * MIN_POINTS:
            key, key_t, key_pts = cur, t, cur_pts
            prev_idx, prev_pos = np.arange(len(key_pts)), key_pts.astype(np.float64)
        elif m is not None:
            prev_idx, prev_pos = m.idx, m.pos
        else:
            prev_idx, prev_pos = np.zeros(0, np.int64), np.zeros((0, 2))
        prev, prev_ex, prev_pts = cur, cur_ex, cur_pts
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    base = np.linalg.inv(to0[reference])
    hom = base[None] @ to0
    hom /= hom[:, 2:3, 2:3]
    hom[reference] = np.eye(3)
    return CameraResult(homographies=hom, rms=rms, inliers=inliers, reference=int(reference))


def reprojection_error(h_est: np.ndarray, h_true: np.ndarray, width: int, height: int, n: int = 20) -> np.ndarray:
    """Distance between two homographies' images of a grid over the frame.

    Parameters
    ----------
    h_est, h_true : (3, 3) homographies of the same direction (e.g. frame t -> reference).
    width, height : frame size in pixels; the grid spans pixel centres 0..width-1, 0..height-1.
    n : grid points per side.

    Returns
    -------
    (n * n,) float64 distances in pixels of the target frame.
    """
    xs, ys = np.meshgrid(np.linspace(0, width - 1, n), np.linspace(0, height - 1, n))
    pts = np.stack([xs.ravel(), ys.ravel()], axis=1)
    return np.linalg.norm(project(np.asarray(h_est, np.float64), pts) - project(np.asarray(h_true, np.float64), pts),
                          axis=1)


def viewport_montage(frames, homographies, *, every: int = 10, max_size: int = 1600) -> np.ndarray:
    """The camera-compensated clip on one canvas, like the paper's Fig. 2 (left).

    Every ``every``-th frame (and the last) is warped by its homography into the reference grid,
    later frames over earlier ones, on a canvas grown to hold every frame's viewport and scaled
    down to fit ``max_size`` pixels on its longer side; each viewport is outlined in yellow (2 px).

    Parameters
    ----------
    frames : a frame source (``len``, ``get``).
    homographies : (T, 3, 3) frame t -> reference.
    every : frame step (>= 1).
    max_size : longest canvas side in pixels.

    Returns
    -------
    (H, W, 3) uint8 RGB. Its size is ``ceil(extent * scale)`` of the union of the viewports'
    pixel-edge corners (``(-0.5, -0.5)`` to ``(W - 0.5, H - 0.5)``), ``scale = min(1, max_size /
    longest extent)``.
    """
    homographies = np.asarray(homographies, np.float64)
    n = len(homographies)
    if n == 0:
        raise ValueError("viewport_montage needs at least one frame")
    ts = list(range(0, n, max(1, int(every))))
    if ts[-1] != n - 1:
        ts.append(n - 1)
    first = np.asarray(frames.get(ts[0]))
    h, w = first.shape[:2]
    corners = np.array([[-0.5, -0.5], [w - 0.5, -0.5], [w - 0.5, h - 0.5], [-0.5, h - 0.5]])
    quads = [project(homographies[t], corners) for t in ts]
    allq = np.concatenate(quads)
    lo, hi = allq.min(axis=0), allq.max(axis=0)
    scale = min(1.0, max_size / float(max(hi - lo)))
    size = np.maximum(1, np.ceil((hi - lo) * scale - 1e-9)).astype(int)
    # Canvas pixel centre (i, j) sits at reference point lo + (j + 0.5, i + 0.5) / scale.
    place = np.array([[scale, 0, -scale * lo[0] - 0.5], [0, scale, -scale * lo[1] - 0.5], [0, 0, 1.0]])
    canvas = np.zeros((size[1], size[0], 3), np.uint8)
    for t in ts:
        img = first if t == ts[0] else np.asarray(frames.get(t))
        m = place @ homographies[t]
        warped = cv2.warpPerspective(img, m, (size[0], size[1]), flags=cv2.INTER_LINEAR)
        cover = cv2.warpPerspective(np.full((h, w), 255, np.uint8), m, (size[0], size[1]), flags=cv2.INTER_NEAREST)
        canvas[cover > 0] = warped[cover > 0]
    for quad in quads:
        q = quad * scale - scale * lo - 0.5
        cv2.polylines(canvas, [np.rint(q * 16).astype(np.int32)], True, _YELLOW, 2, cv2.LINE_8, 4)
    return canvas


def outline_exclusion(outlines: dict[str, np.ndarray], frame: int, size: tuple[int, int], grow: int = 8):
    """An ``exclude`` for :func:`estimate_camera`: the outlined features, grown by ``grow`` px, in
    the one frame where they are known (None elsewhere).

    That frame is the first keyframe when it is frame 0, so the features' corners stay out of
    every match against it, not just one pair.

    Parameters
    ----------
    outlines : dict of (N, 2) polygons, image pixels of ``frame``.
    size : (width, height) of the frames.
    """
    from .polygons import polygon_mask

    m = np.zeros((size[1], size[0]), np.uint8)
    for p in outlines.values():
        m |= polygon_mask(p, size).astype(np.uint8)
    m = cv2.dilate(m, np.ones((2 * grow + 1, 2 * grow + 1), np.uint8)).astype(bool)
    return lambda t: m if t == frame else None
