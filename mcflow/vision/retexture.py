"""The feature's own texture behind what stands in front of it (paper Sec. 4.3): the occluded pixels
of a frame re-textured from neighbouring frames where the feature shows there, through its LCAT,
so a later warp of the feature's cell moves feature texture, not the occluder."""

from __future__ import annotations

from collections.abc import Callable

import cv2
import numpy as np


def retexture(t: int, want: np.ndarray, image: np.ndarray, feature, homographies: np.ndarray,
              get_frame: Callable[[int], np.ndarray], usable_at: Callable[[int], np.ndarray],
              reach: int = 8) -> np.ndarray:
    """Colours for the ``want`` pixels of frame ``t`` (in ``np.nonzero(want)`` order), (n, 3) uint8.

    Parameters
    ----------
    t : the frame.
    want : (H, W) bool, the occluded pixels of the feature at ``t``.
    image : (H, W, 3) uint8, frame ``t`` (for what no neighbour shows: inpainted from it).
    feature : :class:`mcflow.vision.tracks.FeatureTrack` (its LCAT moves the point between frames).
    homographies : (T, 3, 3) frame-k pixels -> compensated pixels.
    get_frame : ``k -> (H, W, 3) uint8``.
    usable_at : ``k -> (H, W) bool``, where frame ``k`` shows the feature itself (unoccluded).
    reach : look at frames ``t +- 1, t +- 2, ...`` up to this far.
    """
    ys, xs = np.nonzero(want)
    out = np.zeros((len(xs), 3), np.uint8)
    if len(xs) == 0:
        return out
    hom = np.asarray(homographies, np.float64)
    h, w = want.shape
    todo = np.ones(len(xs), bool)
    pts = np.stack([xs, ys, np.ones_like(xs)], axis=1).astype(np.float64)
    back = np.linalg.inv(feature.matrix(t)) @ hom[t]          # frame-t pixels -> the outline frame
    for d in range(1, int(reach) + 1):
        for k in (t + d, t - d):
            if not todo.any():
                break
            if not 0 <= k < min(len(feature), len(hom)):
                continue
            q = pts[todo] @ (np.linalg.inv(hom[k]) @ feature.matrix(k) @ back).T
            qx, qy = q[:, 0] / q[:, 2], q[:, 1] / q[:, 2]
            ix, iy = np.rint(qx).astype(np.int64), np.rint(qy).astype(np.int64)
            inside = (ix >= 0) & (ix < w) & (iy >= 0) & (iy < h)
            ok = np.zeros(len(qx), bool)
            ok[inside] = np.asarray(usable_at(k), bool)[iy[inside], ix[inside]]
            if not ok.any():
                continue
            frame = np.asarray(get_frame(k))
            got = cv2.remap(frame, qx[ok].astype(np.float32).reshape(1, -1), qy[ok].astype(np.float32).reshape(1, -1),
                            cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE).reshape(-1, 3)
            idx = np.flatnonzero(todo)[ok]
            out[idx] = got
            todo[idx] = False
    if todo.any():   # what no neighbour showed: inpainted from the frame round it
        x0, x1, y0, y1 = xs.min(), xs.max() + 1, ys.min(), ys.max() + 1
        pad = 4
        bx0, by0, bx1, by1 = max(x0 - pad, 0), max(y0 - pad, 0), min(x1 + pad, w), min(y1 + pad, h)
        patch = np.array(image[by0:by1, bx0:bx1], np.uint8)
        hole = np.zeros(patch.shape[:2], np.uint8)
        hole[ys[todo] - by0, xs[todo] - bx0] = 1
        done = np.flatnonzero(~todo)
        patch[ys[done] - by0, xs[done] - bx0] = out[done]
        filled = cv2.inpaint(patch, hole, 3, cv2.INPAINT_TELEA)
        out[todo] = filled[ys[todo] - by0, xs[todo] - bx0]
    return out
