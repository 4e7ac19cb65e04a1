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
    for k in neighbours(t, len(hom), reach):
        if not todo.any():
            break
        used += 1
        m = to_t @ hom[k]   # frame-k pixels -> frame-t pixels
        # usable: inside frame k and off its features, one pixel in so bilinear taps stay usable
        usable = cv2.erode((~covered(k)).astype(np.uint8), np.ones((3, 3), np.uint8), borderValue=0)
        seen = cv2.warpPerspective(usable, m, (w, h), flags=cv2.INTER_NEAREST, borderValue=0).astype(bool)
        take = todo & seen
        if not take.any():
            continue
        warped = cv2.warpPerspective(np.asarray(get_frame(k)), m, (w, h), flags=cv2.INTER_LINEAR,
                                     borderMode=cv2.BORDER_REPLICATE)
        image[take] = warped[take]
        todo &= ~take
    if todo.any():
        image = cv2.inpaint(image, todo.astype(np.uint8), 3, cv2.INPAINT_TELEA)
    return Plate(image=image, hole=hole, inpainted=todo, frames_used=used)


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
