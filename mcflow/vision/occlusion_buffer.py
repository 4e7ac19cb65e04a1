"""The occlusion buffer (paper Sec. 4.3): what stood in front of each feature, remembered.

Templates (:mod:`mcflow.vision.occluders`) are accumulated over time, each pixel with its colour,
in the compensated (world) coordinates of the camera; a pixel is forgotten when the colour now seen
there differs from the stored one by more than the tolerance (the occluder moved, or a feature now
passes in front of it). The whole clip is at hand, so time runs both ways: forwards from where a
template was found, and backwards from it (a static occluder was there before it was found). The
buffer at frame t says where, along the path the feature took, something lies in front of it: its
cues are hidden there.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

from .canvas import Canvas
from .occluders import BLUR, Box, colour_distance, extend, occluder_template, smooth, stays_put
from .plate import backwards
from .retexture import retexture

_MOVED_ON = 0.3      # a template is judged against frames where the feature has moved this share of its radius
_RETEXTURE_REACH = 8  # frames each way the feature's texture behind an occluder is looked for


class OcclusionBuffer:
    """The occlusion buffer of one feature: occluding pixels with their colours, kept on a
    :class:`Canvas` so they stay on the static world under a moving camera.

    Parameters
    ----------
    canvas : the clip's :class:`Canvas`.
    tolerance : a stored pixel whose colour now differs by more than this (levels) is forgotten.
    """

    def __init__(self, canvas: Canvas, *, tolerance: float = 20.0):
        self.canvas = canvas
        self.colour = np.zeros(canvas.shape + (3,), np.float32)
        self.valid = np.zeros(canvas.shape, bool)
        self.tolerance = float(tolerance)

    def update(self, t: int, frame: np.ndarray, template: np.ndarray) -> np.ndarray:
        """Forget what frame ``t`` shows has changed, add frame ``t``'s template, and return the
        buffer in frame-t pixels ((H, W) bool).

        ``frame`` is (H, W, 3) uint8 or :func:`smooth`-ed float32.
        """
        img = frame if frame.dtype == np.float32 else smooth(frame)
        w, h = self.canvas.size
        if self.valid.any():
            ys, xs = np.nonzero(self.valid)
            inv = np.linalg.inv(self.canvas.to_canvas(t))
            pts = np.stack([xs, ys, np.ones_like(xs)], axis=1).astype(np.float64) @ inv.T
            ix = np.rint(pts[:, 0] / pts[:, 2]).astype(np.int64)
            iy = np.rint(pts[:, 1] / pts[:, 2]).astype(np.int64)
            seen = (ix >= 0) & (ix < w) & (iy >= 0) & (iy < h)
            now = img[iy[seen], ix[seen]]
            gone = colour_distance(now, self.colour[ys[seen], xs[seen]]) > self.tolerance
            self.valid[ys[seen][gone], xs[seen][gone]] = False
        tmpl = np.asarray(template, bool)
        if tmpl.any():
            cy, cx, ok = self.canvas.splat(t, tmpl)
            ys, xs = np.nonzero(tmpl)
            self.valid[cy, cx] = True
            self.colour[cy, cx] = img[ys[ok], xs[ok]]
        return self.view(t) | tmpl

    def view(self, t: int) -> np.ndarray:
        """The buffer seen from frame ``t`` ((H, W) bool)."""
        return self.canvas.view(t, self.valid)


@dataclass(frozen=True)
class SparseMask:
    """A bool mask of a frame kept as its bounding box, bit-packed (``np.packbits`` of the box's rows)."""

    x0: int
    y0: int
    width: int
    height: int
    bits: np.ndarray     # uint8, packbits of the (height, width) box, row-major

    @classmethod
    def of(cls, mask: np.ndarray) -> "SparseMask":
        box = Box.around(np.asarray(mask, bool), 0)
        if box is None:
            return cls(0, 0, 0, 0, np.zeros(0, np.uint8))
        part = np.ascontiguousarray(mask[box.slice], bool)
        return cls(box.x0, box.y0, box.x1 - box.x0, box.y1 - box.y0, np.packbits(part.ravel()))

    @property
    def empty(self) -> bool:
        return self.width == 0

    def full(self, size: tuple[int, int]) -> np.ndarray:
        """The (H, W) bool mask of a ``size = (width, height)`` frame."""
        out = np.zeros((size[1], size[0]), bool)
        if self.width:
            n = self.width * self.height
            out[self.y0:self.y0 + self.height, self.x0:self.x0 + self.width] = (
                np.unpackbits(self.bits, count=n).astype(bool).reshape(self.height, self.width))
        return out


@dataclass(frozen=True)
class OcclusionSet:
    """Per feature and frame: the template of occluding pixels (``front``) and the occlusion
    buffer seen from that frame (``buffer``), as :class:`SparseMask` tuples, and the feature's own
    colours behind the template (``behind``: (n, 3) uint8 per frame, in ``np.nonzero`` order of
    its ``front`` mask)."""

    width: int
    height: int
    front: dict          # name -> tuple of SparseMask, one per frame
    buffer: dict         # name -> tuple of SparseMask, one per frame
    behind: dict = None  # name -> tuple of (n, 3) uint8 arrays, one per frame
    moved: SparseMask = None  # where anything was ever seen moving, on the clip's Canvas

    def ever_moved(self, t: int, homographies: np.ndarray) -> np.ndarray | None:
        """(H, W) bool: frame ``t``'s pixels where anything was ever seen moving (nothing there is
        a static occluder; :func:`changed`), ``homographies`` the tracks' camera; None: not kept."""
        if self.moved is None:
            return None
        canvas = Canvas(homographies, (self.width, self.height))
        return canvas.view(t, self.moved.full((canvas.shape[1], canvas.shape[0])))

    def hidden(self, name: str, t: int, more: np.ndarray | None = None) -> np.ndarray | None:
        """(H, W) bool: where the cues of feature ``name`` at frame ``t`` are hidden (None: nowhere),
        the buffer with ``more`` occluding pixels where given ((H, W) bool)."""
        masks = self.buffer.get(name)
        if masks is None or not 0 <= t < len(masks) or masks[t].empty:
            return None
        # grown by the occluder's own anti-aliased edge (1 px, which mixes with what is behind it)
        # and the reach of the blur colours are compared after (a template stops that short of an
        # edge against a dark background)
        r = 1 + int(np.ceil(BLUR))
        disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
        held = masks[t].full((self.width, self.height))
        return cv2.dilate((held if more is None else held | more).astype(np.uint8), disc) > 0

    def in_front(self, name: str, t: int) -> np.ndarray:
        """(H, W) bool: the occluding pixels in front of feature ``name`` at frame ``t``."""
        return self.front[name][t].full((self.width, self.height))

    def texture_behind(self, name: str, t: int) -> np.ndarray | None:
        """(n, 3) uint8: the feature's own colours at its ``in_front`` pixels (``np.nonzero`` order)."""
        return None if not self.behind or name not in self.behind else self.behind[name][t]


def changed(frames, canvas: Canvas, *, tolerance: float = 20.0, read=None, progress=None) -> np.ndarray:
    """Where anything ever moved: the canvas pixels whose colour changed by more than
    ``tolerance`` between two consecutive frames (the earlier warped into the later by the
    camera), at any time of the clip, less two pixels round each changed area (an occluder's own
    edge mixes with what passes behind it, and must stay unchanged). Nothing there is a static
    occluder; a feature passing leaves its whole path changed.

    ``read(t)`` gives frame ``t`` :func:`smooth`-ed (default: from ``frames``); ``progress``, a
    bar (``update(1)`` per frame) or None.
    """
    read = read or (lambda t: smooth(np.asarray(frames.get(t))))
    w, h = canvas.size
    out = np.zeros(canvas.shape, bool)
    prev = None
    for t in range(len(frames)):
        f = read(t)
        if prev is not None:
            m = np.linalg.inv(canvas.hom[t]) @ canvas.hom[t - 1]      # frame t-1 pixels -> frame t pixels
            if np.allclose(m, np.eye(3), atol=1e-9):
                moved = colour_distance(f, prev) > tolerance
            else:
                warped = cv2.warpPerspective(prev, m, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
                inside = cv2.warpPerspective(np.ones((h, w), np.uint8), m, (w, h), flags=cv2.INTER_NEAREST,
                                             borderValue=0).astype(bool)
                moved = inside & (colour_distance(f, warped) > tolerance)
            if moved.any():
                cy, cx, _ = canvas.splat(t, moved)
                out[cy, cx] = True
        prev = f
        if progress is not None:
            progress.update(1)
    return cv2.erode(out.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)


def heading(tracks, name: str, t: int, span: int = 3) -> np.ndarray:
    """The direction feature ``name`` moves in at frame ``t``, in frame-t image pixels: its
    centroid from ``t - span`` to ``t + span`` (clipped to the track)."""
    ft = tracks.features[name]
    hom = np.asarray(tracks.homographies, np.float64)
    a, b = max(t - span, 0), min(t + span, len(ft) - 1)
    to_image = np.linalg.inv(hom[min(t, len(hom) - 1)])
    ends = np.array([[*ft.centroid_at(a), 1.0], [*ft.centroid_at(b), 1.0]]) @ to_image.T
    ends = ends[:, :2] / ends[:, 2:]
    return ends[1] - ends[0]


def _partner(centres: np.ndarray, t: int, distance: float) -> list[int]:
    """The nearest frames before and after ``t`` whose centroid is at least ``distance`` from
    frame t's (image pixels of each frame; NaN rows are skipped)."""
    out = []
    for step in (-1, 1):
        k = t + step
        while 0 <= k < len(centres):
            d = centres[k] - centres[t]
            if np.all(np.isfinite(d)) and float(np.hypot(*d)) >= distance:
                out.append(k)
                break
            k += step
    return out


def occlusion_set(frames, plates, tracks, *, tolerance: float = 20.0, band: int = 1, progress=None) -> OcclusionSet:
    """Templates and buffers of every tracked feature over a clip.

    Four passes over the frames. The first finds, on the world canvas, where anything ever moved
    (:func:`changed`): nothing there is a static occluder. The second finds each frame's candidate
    templates (:func:`occluder_template`). The third keeps the parts of them that stay put while
    the feature moves on (:func:`stays_put`, against the nearest frames before and after where
    the feature has moved :data:`_MOVED_ON` of its radius), re-textures them with the feature's own
    colours from the neighbouring frames where it shows there (:func:`mcflow.vision.retexture.retexture`)
    and runs the buffers forwards; the fourth runs them backwards, from the end (a static occluder
    was in front before it was found as well as after): a frame's buffer is both. In both, where
    the feature's region covers more of an occluder its buffer holds than the frame's template
    found (nothing moved beyond it there), the template follows the occluder on (:func:`extend`).

    Parameters
    ----------
    frames, plates : frame sources (``len``, ``get(t)``): the clip and its background plates.
    tracks : :class:`mcflow.vision.tracks.TrackSet`.
    tolerance, band : as in :func:`occluder_template` (``tolerance`` also forgets buffer pixels
        and tells a change between frames).
    progress : optional ``progress(total) -> bar`` (counts every pass).
    """
    from .polygons import polygon_mask

    n = len(frames)
    if len(plates) != n:
        raise ValueError(f"{len(plates)} plates for {n} frames")
    size = (int(tracks.width), int(tracks.height))
    hom = np.asarray(tracks.homographies, np.float64)
    if len(hom) != n:
        raise ValueError(f"{len(hom)} camera homographies for {n} frames")
    names = list(tracks.features)
    canvas = Canvas(hom, size)
    inv = np.linalg.inv(hom)

    def region_at(k: str, t: int) -> np.ndarray | None:
        ft = tracks.features[k]
        if t >= len(ft) or ft.lost[t]:
            return None
        r = polygon_mask(ft.contour(t, hom[t]), size)
        return r if r.sum() >= 16 else None

    # frames near t, kept for re-texturing (which samples t +- _RETEXTURE_REACH) and read once per pass
    raw = lru_cache(maxsize=2 * _RETEXTURE_REACH + 2)(lambda k: np.asarray(frames.get(k)))

    def read(t: int) -> np.ndarray:
        img = raw(t)
        if img.shape[:2] != (size[1], size[0]):
            raise ValueError(f"frame {t} is {img.shape[1]}x{img.shape[0]}, the tracks {size[0]}x{size[1]}")
        return smooth(img)

    bar = progress(4 * n) if progress is not None else None
    try:
        moved = changed(frames, canvas, tolerance=tolerance, read=read, progress=bar)
        cands = {k: [] for k in names}
        radius = {k: np.full(n, np.nan) for k in names}
        centres = {k: np.full((n, 2), np.nan) for k in names}
        for t in range(n):
            f, p, seen = read(t), None, None
            for k in names:
                region = region_at(k, t)
                tmpl = np.zeros((size[1], size[0]), bool)
                if region is not None:
                    if p is None:
                        p, seen = smooth(np.asarray(plates.get(t))), canvas.view(t, moved)
                    tmpl = occluder_template(f, p, region, tolerance=tolerance, band=band, seen=seen,
                                             direction=heading(tracks, k, t))
                    ys, xs = np.nonzero(region)
                    centres[k][t] = (xs.mean(), ys.mean())
                    radius[k][t] = np.sqrt(len(xs) / np.pi)
                cands[k].append(SparseMask.of(tmpl))
            if bar is not None:
                bar.update(1)
        buffers = {k: OcclusionBuffer(canvas, tolerance=tolerance) for k in names}
        front = {k: [] for k in names}
        held = {k: [] for k in names}
        behind = {k: [] for k in names}
        @lru_cache(maxsize=4 * _RETEXTURE_REACH + 4)
        def usable(k: str, u: int) -> np.ndarray:
            """Where frame u shows feature k itself: its region less its edge and what stood in front."""
            region = region_at(k, u)
            if region is None:
                return np.zeros((size[1], size[0]), bool)
            inner = cv2.erode(region.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
            return inner & ~cands[k][u].full(size)

        @lru_cache(maxsize=2)
        def plate_and_seen(t: int) -> tuple[np.ndarray, np.ndarray]:
            return smooth(np.asarray(plates.get(t))), canvas.view(t, moved)

        def further(k: str, t: int, f: np.ndarray, now: np.ndarray, known: np.ndarray) -> np.ndarray:
            """What more of the occluders the buffer holds (``now``) feature k's region covers at t
            (:func:`extend`), less what is ``known`` already; added to the buffer."""
            region = region_at(k, t)
            if region is None or not now.any():
                return np.zeros(now.shape, bool)
            p, seen = plate_and_seen(t)
            more = extend(now, f, p, region, tolerance=tolerance, band=band, seen=seen) & ~known
            if more.any():
                buffers[k].update(t, f, more)
            return more

        def texture(k: str, t: int, tmpl: np.ndarray) -> np.ndarray:
            return (retexture(t, tmpl, raw(t), tracks.features[k], hom, raw, lambda u: usable(k, u),
                              reach=_RETEXTURE_REACH) if tmpl.any() else np.zeros((0, 3), np.uint8))

        for t in range(n):
            f = read(t)
            for k in names:
                tmpl = cands[k][t].full(size)
                if tmpl.any():
                    ft = tracks.features[k]
                    keep = np.zeros(tmpl.shape, bool)
                    for u in _partner(centres[k], t, max(2.0, _MOVED_ON * radius[k][t])):
                        world = inv[u] @ hom[t]
                        along = inv[u] @ ft.matrix(u) @ np.linalg.inv(ft.matrix(t)) @ hom[t]
                        keep |= stays_put(tmpl, cands[k][u].full(size), world, along)
                    tmpl = keep
                now = buffers[k].update(t, f, tmpl)
                tmpl |= further(k, t, f, now, tmpl)
                front[k].append(SparseMask.of(tmpl))
                held[k].append(SparseMask.of(now | tmpl))
                behind[k].append(texture(k, t, tmpl))
            if bar is not None:
                bar.update(1)
        # A static occluder stood where it was found before it was found, too: a second buffer,
        # run from the end, remembers each template back to the frames whose colour still shows it
        # (a streak drawn beside the feature reaches a post before the feature itself does).
        buffers = {k: OcclusionBuffer(canvas, tolerance=tolerance) for k in names}
        for t, img in backwards(raw, n):
            f = smooth(img)
            for k in names:
                tmpl = front[k][t].full(size)
                back = buffers[k].update(t, f, tmpl)
                more = further(k, t, f, back, tmpl | held[k][t].full(size))
                if more.any():
                    front[k][t] = SparseMask.of(tmpl | more)
                    behind[k][t] = texture(k, t, tmpl | more)
                    back |= more
                if back.any():
                    held[k][t] = SparseMask.of(held[k][t].full(size) | back)
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    return OcclusionSet(size[0], size[1], {k: tuple(v) for k, v in front.items()},
                        {k: tuple(v) for k, v in held.items()}, {k: tuple(v) for k, v in behind.items()},
                        SparseMask.of(moved))
