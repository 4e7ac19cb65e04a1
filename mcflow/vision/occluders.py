"""What stands in front of a feature (paper Sec. 4.3): the template of occluding pixels at a frame.

Inside a feature's tracked region at frame t, a pixel that looks like the background plate there
(the static world, filled from frames where the feature was elsewhere) and that never changed
over the clip is not the feature: something of the static world stands in front of it. Such a
pixel must also have things moving on both sides of it (the feature passed behind it, rather than
the region being larger than the feature across its path), and small specks are dropped (a dark
patch of the feature over a dark background). From that seed the template grows, ring by ring,
over pixels of the same colour as their accepted neighbours (and, inside the region, still like the
plate): a post or a trunk found across the feature's middle is followed out to the edges of the
feature's path, where the streaks are drawn. Finally only what stays put in the world while the
feature moves on is kept (:func:`stays_put`): a gap in an articulated feature, or background in a
region that lags its feature, moves along with it. Where nothing moved on an occluder's far side
(the feature bounces by a post's foot), no seed is found there, but what is already known of the
occluder is followed on by colour into the region (:func:`extend`). The buffer that remembers the
templates over time is :mod:`mcflow.vision.occlusion_buffer`.

Colours are compared after a small blur (sensor noise and JPEG blocks), as the largest channel
difference in 8-bit levels.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

BLUR = 1.0          # px, sigma of the blur before colours are compared
_MIN_SPECK = 0.004   # seed components smaller than this share of the region (and 4 px) are dropped
# Besides the motion, the directions a template pixel may have motion seen on both sides along (at
# a bounce the motion of the frames around is no direction at all).
_AXES = (np.array([1.0, 0.0]), np.array([0.0, 1.0]), np.array([1.0, 1.0]), np.array([1.0, -1.0]))


def smooth(image: np.ndarray) -> np.ndarray:
    """The image as float32, blurred by :data:`BLUR` (what colours are compared on)."""
    return cv2.GaussianBlur(np.asarray(image), (0, 0), BLUR).astype(np.float32)


def colour_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Largest channel difference of two (..., 3) colour arrays."""
    return np.abs(np.asarray(a, np.float32) - np.asarray(b, np.float32)).max(axis=-1)


@dataclass(frozen=True)
class Box:
    """A pixel box ``[x0, x1) x [y0, y1)`` of a frame."""

    x0: int
    y0: int
    x1: int
    y1: int

    @property
    def slice(self):
        return np.s_[self.y0:self.y1, self.x0:self.x1]

    @classmethod
    def around(cls, mask: np.ndarray, pad: int) -> "Box | None":
        ys, xs = np.nonzero(mask)
        if len(xs) == 0:
            return None
        h, w = mask.shape
        return cls(max(int(xs.min()) - pad, 0), max(int(ys.min()) - pad, 0),
                   min(int(xs.max()) + pad + 1, w), min(int(ys.max()) + pad + 1, h))


def occluder_template(frame: np.ndarray, plate: np.ndarray, region: np.ndarray, *, tolerance: float = 20.0,
                      band: int = 4, reach: int | None = None, seen: np.ndarray | None = None,
                      direction: np.ndarray | None = None, min_visible: float = 0.1) -> np.ndarray:
    """The pixels of the static world that may stand in front of a feature at one frame: the
    candidates that :func:`stays_put` then tells from what moves along with the feature.

    Parameters
    ----------
    frame, plate : (H, W, 3) uint8 (or already :func:`smooth`-ed float32): frame t, and its
        background plate (the same frame with the tracked features removed).
    region : (H, W) bool, the feature's tracked region at t.
    tolerance : colour distance (levels) under which a pixel looks like the plate, and under which
        a grown pixel has its neighbours' colour.
    band : px; the seed is looked for at least ``band`` px inside the region, where the tracked
        contour's error cannot put background.
    reach : px the template may grow beyond its seed (default: half the equivalent radius plus
        the band), enough to follow an occluder to the edge of the feature's path.
    seen : (H, W) bool, where anything was seen moving at some frame (:func:`changed`): nothing
        there is a static occluder (a region that lags its feature covers background it has just
        shown). And every pixel of the template must have pixels where something was seen moving
        on both sides of it, along the motion or along one of the axes and diagonals, within the
        region's diameter: the feature passed behind it (rather than the region being larger than
        the feature across its path). None: no such knowledge.
    direction : (2,) the feature's direction of motion at t (image pixels), or None.
    min_visible : nothing is found when less than this share of the region shows something other
        than the plate: the feature is not there (lost by the tracker, or wholly hidden, when
        the buffer carries what earlier frames found).

    Returns
    -------
    (H, W) bool template (empty where nothing of the static world is in front).
    """
    region = np.asarray(region, bool)
    out = np.zeros(region.shape, bool)
    area = int(region.sum())
    if area < 16:
        return out
    radius = float(np.sqrt(area / np.pi))
    reach = int(np.ceil(0.5 * radius + band)) if reach is None else int(reach)
    box = Box.around(region, max(reach, int(np.ceil(2.0 * radius))) + 2)   # what `between` looks at
    view = _view(frame, plate, region, box, tolerance, min_visible, seen)
    if view is None:
        return out
    f, reg, like_plate, free = view
    seed = like_plate & core(reg, band) & free
    allowed = (like_plate | ~reg) & free   # inside the region only what still looks like the plate
    straddled = None
    if seen is not None:
        near = np.asarray(seen, bool)[box.slice]
        dirs = _AXES if direction is None else (direction, *_AXES)
        straddled = np.logical_or.reduce([between(allowed, near, d, 2.0 * radius) for d in dirs])
        seed &= straddled
    seed = _drop_specks(seed, max(4, int(_MIN_SPECK * area)))
    if not seed.any():
        return out
    grown = grow_by_colour(seed, f, allowed if straddled is None else allowed & straddled,
                           tolerance=tolerance, steps=reach)
    if straddled is not None:
        # Beyond the edges of the feature's path nothing moved on the far side of the occluder, yet
        # it is still in front there (where a streak beside the path is drawn, over the top of an
        # arc): grow on by colour alone, over what never changed, `reach` px at most.
        grown = grow_by_colour(grown, f, allowed, tolerance=tolerance, steps=reach)
    out[box.slice] = grown
    return out


def _view(frame, plate, region, box: Box, tolerance: float, min_visible: float, seen):
    """Inside ``box``: the smoothed frame, the region, where the frame looks like the plate and where
    nothing was ever seen moving; None where less than ``min_visible`` of the region shows
    something other than the plate (the feature is not there)."""
    f = frame[box.slice] if frame.dtype == np.float32 else smooth(frame[box.slice])
    p = plate[box.slice] if plate.dtype == np.float32 else smooth(plate[box.slice])
    reg = region[box.slice]
    like_plate = colour_distance(f, p) <= tolerance
    if (reg & ~like_plate).sum() < min_visible * int(region.sum()):
        return None
    free = np.ones(reg.shape, bool) if seen is None else ~np.asarray(seen, bool)[box.slice]
    return f, reg, like_plate, free


def extend(held: np.ndarray, frame: np.ndarray, plate: np.ndarray, region: np.ndarray, *,
           tolerance: float = 20.0, band: int = 4, seen: np.ndarray | None = None,
           min_visible: float = 0.1) -> np.ndarray:
    """The further pixels of an occluder already known to stand in front of a feature that the
    feature's region covers at frame t, where :func:`occluder_template` finds no seed (nothing
    moved on their far side: the ball bounces on the floor by a post's foot as it leaves it).

    ``held`` (frame-t pixels: the occlusion buffer, from other frames' templates) grows by colour,
    as a template grows from its seed, over the pixels that look like the plate inside the region
    and never changed (``seen``), and beyond the region as far as a template reaches; only the
    grown parts that reach into the region are kept. Arguments as in :func:`occluder_template`.

    Returns
    -------
    (H, W) bool: the new pixels (none of ``held``'s).
    """
    region = np.asarray(region, bool)
    out = np.zeros(region.shape, bool)
    area = int(region.sum())
    if area < 16 or not np.any(held):
        return out
    radius = float(np.sqrt(area / np.pi))
    reach = int(np.ceil(0.5 * radius + band))
    box = Box.around(region, 2 * reach + 2)
    seed = np.asarray(held, bool)[box.slice]
    if not seed.any():
        return out
    view = _view(frame, plate, region, box, tolerance, min_visible, seen)
    if view is None:
        return out
    f, reg, like_plate, free = view
    near = cv2.distanceTransform((~reg).astype(np.uint8), cv2.DIST_L2, 5) <= reach
    grown = grow_by_colour(seed, f, (like_plate | ~reg) & free & near, tolerance=tolerance,
                           steps=int(np.ceil(2 * radius)) + reach) & ~seed
    n, labels = cv2.connectedComponents(grown.astype(np.uint8), connectivity=8)
    if n > 1:
        into = np.zeros(n, bool)
        into[np.unique(labels[grown & reg])] = True
        into[0] = False
        out[box.slice] = into[labels]
    return out


def between(mask: np.ndarray, seen: np.ndarray, direction: np.ndarray, length: float) -> np.ndarray:
    """(H, W) bool: the pixels of ``mask`` with a ``seen`` pixel both ahead and behind along
    ``direction``, within ``length`` px (two directional dilations of ``seen``)."""
    d = np.asarray(direction, np.float64)
    norm = float(np.hypot(*d))
    if norm < 1e-9 or not mask.any() or not seen.any():
        return np.zeros(mask.shape, bool)
    d = d / norm
    n = max(int(np.ceil(length)), 1)
    src = np.asarray(seen, np.uint8)
    out = np.asarray(mask, bool).copy()
    for sign in (1.0, -1.0):
        kernel = np.zeros((2 * n + 1, 2 * n + 1), np.uint8)
        end = (int(round(n + sign * n * d[0])), int(round(n + sign * n * d[1])))
        cv2.line(kernel, (n, n), end, 1, 1)
        kernel[n, n] = 0            # strictly ahead (or behind), not the pixel itself
        if not kernel.any():
            return np.zeros(mask.shape, bool)
        # dilate: dst(p) = max over kernel offsets o of src(p + o - anchor)
        out &= cv2.dilate(src, kernel, anchor=(n, n), borderType=cv2.BORDER_CONSTANT, borderValue=0).astype(bool)
    return out


def stays_put(template: np.ndarray, other: np.ndarray, world: np.ndarray, feature: np.ndarray) -> np.ndarray:
    """The components of ``template`` (frame t) that stay put in the world rather than move along
    with the feature, judged against ``other``, the candidates of a frame t' where the feature has
    moved on (or back) a little.

    An occluder is static: its pixels at t are still candidates at t' where the camera alone maps
    them (``world``: frame-t pixels -> frame-t' pixels). A gap in an articulated feature, or the
    background in a region larger than its feature, moves with the feature: its pixels are
    candidates at t' where the feature's own motion maps them (``feature``: the LCAT from t to t',
    in frame pixels). A component is kept when the first share is at least the second, and at
    least half its pixels. Both masks are (H, W) bool of one frame size.
    """
    n, labels = cv2.connectedComponents(np.asarray(template, np.uint8), connectivity=8)
    if n <= 1:
        return np.zeros(template.shape, bool)
    ys, xs = np.nonzero(labels)
    lab = labels[ys, xs]
    pts = np.stack([xs, ys, np.ones_like(xs)], axis=1).astype(np.float64)
    h, w = template.shape

    def hits(m: np.ndarray) -> np.ndarray:
        q = pts @ np.asarray(m, np.float64).T
        qx = np.rint(q[:, 0] / q[:, 2]).astype(np.int64)
        qy = np.rint(q[:, 1] / q[:, 2]).astype(np.int64)
        ok = (qx >= 0) & (qx < w) & (qy >= 0) & (qy < h)
        got = np.zeros(len(pts), np.float64)
        got[ok] = other[qy[ok], qx[ok]]
        return np.bincount(lab, weights=got, minlength=n)

    size = np.maximum(np.bincount(lab, minlength=n), 1).astype(np.float64)
    put, along = hits(world) / size, hits(feature) / size
    keep = (put >= along) & (put >= 0.5)
    keep[0] = False
    return keep[labels]


def core(region: np.ndarray, band: int) -> np.ndarray:
    """The pixels of ``region`` at least ``band`` px inside it."""
    region = np.asarray(region, bool)
    depth = cv2.distanceTransform(np.pad(region, 1).astype(np.uint8), cv2.DIST_L2, 5)[1:-1, 1:-1]
    return depth >= float(band)


def _drop_specks(mask: np.ndarray, min_size: int) -> np.ndarray:
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    keep = np.zeros(n, bool)
    keep[1:] = stats[1:, cv2.CC_STAT_AREA] >= min_size
    return keep[labels]


def grow_by_colour(seed: np.ndarray, image: np.ndarray, allowed: np.ndarray, *, tolerance: float,
                   steps: int) -> np.ndarray:
    """Grow ``seed`` ring by ring (8-neighbours), at most ``steps`` rings, over ``allowed`` pixels
    whose colour is within ``tolerance`` of the mean colour of their accepted neighbours, and within
    three times that of the mean colour of the seed component they grow from (so a slow gradient
    does not lead the growth off the occluder).

    Parameters
    ----------
    seed, allowed : (H, W) bool.
    image : (H, W, 3) float32 colours.

    Returns
    -------
    (H, W) bool, ``seed`` and what it grew into.
    """
    acc = np.asarray(seed, bool).copy()
    img = np.asarray(image, np.float32)
    n, labels = cv2.connectedComponents(acc.astype(np.uint8), connectivity=8)
    if n <= 1:
        return acc
    counts = np.bincount(labels.ravel(), minlength=n).astype(np.float64)
    means = np.stack([np.bincount(labels.ravel(), weights=img[..., c].ravel(), minlength=n)
                      for c in range(3)], axis=1).astype(np.float32) / np.maximum(counts, 1)[:, None].astype(np.float32)
    labels = labels.astype(np.uint16)
    kernel = np.ones((3, 3), np.uint8)
    imgp = np.pad(img, ((1, 1), (1, 1), (0, 0)))
    for _ in range(max(int(steps), 0)):
        ring = cv2.dilate(acc.astype(np.uint8), kernel).astype(bool) & ~acc & allowed
        ys, xs = np.nonzero(ring)
        if len(ys) == 0:
            break
        accp, labp = np.pad(acc, 1), np.pad(labels, 1)
        count = np.zeros(len(ys), np.float32)
        total = np.zeros((len(ys), 3), np.float32)
        from_label = np.zeros(len(ys), np.uint16)
        for dy in (0, 1, 2):
            for dx in (0, 1, 2):
                a = accp[ys + dy, xs + dx]
                count += a
                total += imgp[ys + dy, xs + dx] * a[:, None]
                np.maximum(from_label, labp[ys + dy, xs + dx] * a, out=from_label)   # the (largest) neighbouring component
        mean = total / np.maximum(count, 1.0)[:, None]
        colour = img[ys, xs]
        ok = ((colour_distance(colour, mean) <= tolerance)
              & (colour_distance(colour, means[from_label]) <= 3.0 * tolerance))
        if not ok.any():
            break
        acc[ys[ok], xs[ok]] = True
        labels[ys[ok], xs[ok]] = from_label[ok]
    return acc
