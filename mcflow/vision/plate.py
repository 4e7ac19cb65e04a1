"""The background plate of a frame (paper Sec. 4.4): the frame with its tracked features removed.

A feature's region (its mask, dilated by a margin) is filled from the neighbouring frames
t+1, t-1, t+2, t-2, ... in alternation, each warped into frame t through the camera homographies,
taking only the pixels that frame shows of the static world (not covered by any feature there),
until nothing is left or the frames run out; what no frame ever shows is inpainted, and its share
of the region is reported.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class Plate:
    """One frame's plate and how it was made.

    Attributes
    ----------
    image : (H, W, 3) uint8
        Frame t with every feature region filled.
    hole : (H, W) bool
        The region that was filled (the features' masks, dilated).
    inpainted : (H, W) bool
        The part of ``hole`` no neighbouring frame showed, filled by inpainting.
    frames_used : int
        How many neighbouring frames were warped before ``hole`` was filled (or they ran out).
    """

    image: np.ndarray
    hole: np.ndarray
    inpainted: np.ndarray
    frames_used: int

    @property
    def inpainted_share(self) -> float:
        """Fraction of the hole that was inpainted (0 when there is no hole)."""
        n = int(self.hole.sum())
        return float(self.inpainted.sum()) / n if n else 0.0


def neighbours(t: int, frames: int, reach: int | None = None) -> list[int]:
    """``t+1, t-1, t+2, t-2, ...`` inside ``0..frames-1``, at most ``reach`` frames away."""
    reach = frames if reach is None else int(reach)
    out = []
    for d in range(1, reach + 1):
        for k in (t + d, t - d):
            if 0 <= k < frames:
                out.append(k)
    return out


def fill_plate(t: int, get_frame: Callable[[int], np.ndarray], homographies: np.ndarray,
               features_at: Callable[[int], np.ndarray], *, margin: int = 2, reach: int | None = None) -> Plate:
    """The plate of frame ``t``.

    Parameters
    ----------
    t : frame index.
    get_frame : ``k -> (H, W, 3) uint8`` frame ``k``.
    homographies : (T, 3, 3)
        Frame-k image pixels -> reference pixels (the camera's output).
    features_at : ``k -> (H, W) bool``
        Where frame ``k`` shows a feature (any tracked feature).
    margin : int
        Pixels each feature region grows by, to take its anti-aliased edge and blur along.
    reach : int, optional
        Look at most this many frames away (default: the whole clip).

    Returns
    -------
    Plate
    """
    frame = np.asarray(get_frame(t))
    h, w = frame.shape[:2]
    grow = np.ones((2 * margin + 1, 2 * margin + 1), np.uint8) if margin > 0 else None

    def covered(k: int) -> np.ndarray:
        m = np.asarray(features_at(k), bool).astype(np.uint8)
        return (cv2.dilate(m, grow) if grow is not None else m).astype(bool)

    hole = covered(t)
    image = frame.copy()
    todo = hole.copy()
    used = 0
    hom = np.asarray(homographies, np.float64)
    to_t = np.linalg.inv(hom[t])
    ys, xs = np.nonzero(hole)
    if len(xs):
        # only the hole's box of each neighbour is warped (a warp is computed per output pixel,
        # so the box of the whole-frame warp is the same)
        x0, y0 = int(xs.min()), int(ys.min())
        bw, bh = int(xs.max()) + 1 - x0, int(ys.max()) + 1 - y0
        box = np.s_[y0:y0 + bh, x0:x0 + bw]
        shift = np.array([[1.0, 0, -x0], [0, 1.0, -y0], [0, 0, 1.0]])
        part, left = image[box], todo[box]
        for k in neighbours(t, len(hom), reach):
            if not left.any():
                break
            used += 1
            m = shift @ to_t @ hom[k]   # frame-k pixels -> the box of frame t
            # usable: inside frame k and off its features, one pixel in so bilinear taps stay usable;
            # only the part of frame k the box sees (plus the margin and a pixel) is worked out
            src = _source_box(m, bw, bh, w, h, margin + 2)
            if src is None:
                continue
            sx0, sy0, sx1, sy1 = src
            feat = np.asarray(features_at(k), bool)[sy0:sy1, sx0:sx1].astype(np.uint8)
            near = cv2.dilate(feat, grow) if grow is not None else feat
            usable = cv2.erode((near == 0).astype(np.uint8), np.ones((3, 3), np.uint8), borderValue=0)
            into = m @ np.array([[1.0, 0, sx0], [0, 1.0, sy0], [0, 0, 1.0]])
            seen = cv2.warpPerspective(usable, into, (bw, bh), flags=cv2.INTER_NEAREST, borderValue=0).astype(bool)
            take = left & seen
            if not take.any():
                continue
            warped = cv2.warpPerspective(np.asarray(get_frame(k)), m, (bw, bh), flags=cv2.INTER_LINEAR,
                                         borderMode=cv2.BORDER_REPLICATE)
            part[take] = warped[take]
            left &= ~take
    if todo.any():
        image = cv2.inpaint(image, todo.astype(np.uint8), 3, cv2.INPAINT_TELEA)
    return Plate(image=image, hole=hole, inpainted=todo, frames_used=used)


def _source_box(m: np.ndarray, bw: int, bh: int, w: int, h: int, pad: int) -> tuple[int, int, int, int] | None:
    """The box of a ``w`` x ``h`` source frame that the ``bw`` x ``bh`` output of the warp ``m``
    (source -> output pixels) reads, grown by ``pad``; None when it misses the frame."""
    corners = np.array([[0, 0, 1], [bw - 1, 0, 1], [bw - 1, bh - 1, 1], [0, bh - 1, 1]], np.float64)
    src = corners @ np.linalg.inv(m).T
    if np.any(np.abs(src[:, 2]) < 1e-12):
        return 0, 0, w, h
    xy = src[:, :2] / src[:, 2:]
    x0, y0 = int(np.floor(xy[:, 0].min())) - pad, int(np.floor(xy[:, 1].min())) - pad
    x1, y1 = int(np.ceil(xy[:, 0].max())) + pad + 1, int(np.ceil(xy[:, 1].max())) + pad + 1
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, w), min(y1, h)
    return (x0, y0, x1, y1) if x1 > x0 and y1 > y0 else None


def feature_mask(tracks, t: int, size: tuple[int, int]) -> np.ndarray:
    """(H, W) bool: where frame ``t`` shows any tracked feature (its contour in ``t``'s pixels)."""
    from .polygons import polygon_mask

    out = np.zeros((size[1], size[0]), bool)
    hom = np.asarray(tracks.homographies[t], np.float64)
    for ft in tracks.features.values():
        out |= np.asarray(polygon_mask(ft.contour(t, hom), size), bool)
    return out


@dataclass(frozen=True)
class Patch:
    """What the plate of one frame changes: the hole's box ``(x0, y0)`` + ``mask.shape`` and its pixels."""

    x0: int
    y0: int
    mask: np.ndarray     # (h, w) bool, the hole inside the box
    pixels: np.ndarray   # (h, w, 3) uint8, the plate there
    inpainted: int       # hole pixels no other frame showed


def patch_of(plate: Plate) -> Patch:
    """The plate as a patch over its frame: only the hole's box is kept."""
    ys, xs = np.nonzero(plate.hole)
    if len(xs) == 0:
        return Patch(0, 0, np.zeros((0, 0), bool), np.zeros((0, 0, 3), np.uint8), 0)
    x0, x1, y0, y1 = int(xs.min()), int(xs.max()) + 1, int(ys.min()), int(ys.max()) + 1
    return Patch(x0, y0, plate.hole[y0:y1, x0:x1].copy(), plate.image[y0:y1, x0:x1].copy(),
                 int(plate.inpainted.sum()))


def apply_patch(frame: np.ndarray, patch: Patch) -> np.ndarray:
    """``frame`` (not modified) with ``patch`` pasted in."""
    out = np.array(frame, copy=True)
    h, w = patch.mask.shape
    if h and w:
        region = out[patch.y0:patch.y0 + h, patch.x0:patch.x0 + w]
        region[patch.mask] = patch.pixels[patch.mask]
    return out
