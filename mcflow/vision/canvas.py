"""The clip's world canvas: per-pixel knowledge kept on the static world under a moving camera
(the occlusion buffer's, paper Sec. 4.3)."""

from __future__ import annotations

import cv2
import numpy as np


class Canvas:
    """World (compensated) pixels over every frame's view: where per-pixel knowledge that must
    follow the static world under a moving camera is kept.

    Parameters
    ----------
    homographies : (T, 3, 3) frame-t image pixels -> reference pixels.
    size : (width, height) of the frames.
    """

    def __init__(self, homographies: np.ndarray, size: tuple[int, int]):
        self.hom = np.asarray(homographies, np.float64)
        self.size = (int(size[0]), int(size[1]))
        w, h = self.size
        corners = np.array([[0, 0, 1], [w - 1, 0, 1], [w - 1, h - 1, 1], [0, h - 1, 1]], np.float64)
        ref = np.einsum("tij,nj->tni", self.hom, corners)
        ref = ref[..., :2] / ref[..., 2:]
        lo = np.floor(ref.reshape(-1, 2).min(axis=0)) - 2
        hi = np.ceil(ref.reshape(-1, 2).max(axis=0)) + 3
        # A camera that runs off (a degenerate homography) must not make a huge canvas.
        span = np.minimum(hi - lo, 8 * np.array([w, h]))
        self.origin = lo
        self.shape = (int(span[1]), int(span[0]))    # rows, columns

    def to_canvas(self, t: int) -> np.ndarray:
        """3x3: frame-t image pixels -> canvas pixels."""
        shift = np.array([[1, 0, -self.origin[0]], [0, 1, -self.origin[1]], [0, 0, 1]], np.float64)
        return shift @ self.hom[t]

    def splat(self, t: int, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The canvas pixels ``(cy, cx)`` (nearest) of frame t's ``mask`` pixels, and which of
        ``mask``'s pixels (in ``np.nonzero`` order) they are."""
        ys, xs = np.nonzero(mask)
        pts = np.stack([xs, ys, np.ones_like(xs)], axis=1).astype(np.float64) @ self.to_canvas(t).T
        cx = np.rint(pts[:, 0] / pts[:, 2]).astype(np.int64)
        cy = np.rint(pts[:, 1] / pts[:, 2]).astype(np.int64)
        ok = np.flatnonzero((cx >= 0) & (cx < self.shape[1]) & (cy >= 0) & (cy < self.shape[0]))
        return cy[ok], cx[ok], ok

    def view(self, t: int, layer: np.ndarray) -> np.ndarray:
        """A canvas-sized bool ``layer`` seen from frame ``t`` ((H, W) bool, nearest-neighbour)."""
        w, h = self.size
        if not layer.any():
            return np.zeros((h, w), bool)
        warped = cv2.warpPerspective(layer.astype(np.uint8), self.to_canvas(t), (w, h),
                                     flags=cv2.INTER_NEAREST | cv2.WARP_INVERSE_MAP, borderValue=0)
        return warped.astype(bool)
