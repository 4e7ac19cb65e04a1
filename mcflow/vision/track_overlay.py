"""Drawing tracking results over frames (the overlay video)."""

from __future__ import annotations

import cv2
import numpy as np

from ..render.text import halo_text
from .tracks import TrackSet

_COLOURS = [(255, 200, 0), (0, 200, 255), (255, 80, 200), (120, 255, 80), (255, 120, 40), (160, 120, 255)]


def draw_tracks(frame: np.ndarray, tracks: TrackSet, t: int, depth: dict[str, int]) -> np.ndarray:
    """Each feature's contour (solid when visible, thin when occluded), centroid, name, depth code and L_t
    (where it is lost, only "NAME lost" in the top-left corner); a dotted line joins a part's centroid
    to its parent's (:mod:`.parts`).

    Parameters
    ----------
    frame : (H, W, 3) uint8 RGB
        Frame ``t``.
    tracks : TrackSet
    t : int
    depth : dict
        Depth code per feature (0 = nearest).

    Returns
    -------
    (H, W, 3) uint8 RGB, a new image.
    """
    out = np.ascontiguousarray(frame).copy()
    h = tracks.homographies[t]
    for part, parent in sorted(tracks.parents.items()):
        a, b = tracks.features[part], tracks.features[parent]
        if not (a.lost[t] or b.lost[t]):
            _dotted(out, a.centroid_at(t, h), b.centroid_at(t, h))
    for i, (name, ft) in enumerate(sorted(tracks.features.items())):
        col = _COLOURS[i % len(_COLOURS)]
        occluded = bool(ft.occluded[t])
        if ft.lost[t]:   # no pose to draw: say so in the corner, under the frame number
            halo_text(out, f"{name} lost", (8, 36 + 16 * i), 0.45, col)
            continue
        contour = ft.contour(t, h)
        pts = np.round(contour * 4).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(out, [pts], True, col, 1 if occluded else 2, cv2.LINE_AA, shift=2)
        c = ft.centroid_at(t, h)
        cx, cy = int(round(c[0])), int(round(c[1]))
        cv2.drawMarker(out, (cx, cy), col, cv2.MARKER_CROSS, 10, 2, cv2.LINE_AA)
        label = f"{name} d{depth.get(name, '?')} L{ft.confidence[t]:.2f}" + (" occluded" if occluded else "")
        halo_text(out, label, (cx + 8, cy - 8), 0.45, col)
    halo_text(out, f"t={t}", (8, 18), 0.5)
    return out



def _dotted(out: np.ndarray, a: np.ndarray, b: np.ndarray, step: float = 6.0) -> None:
    """White dots (black-rimmed) every ``step`` px from ``a`` to ``b``."""
    n = max(int(np.linalg.norm(b - a) / step), 1)
    for w in np.linspace(0.0, 1.0, n + 1):
        x, y = np.round(((1 - w) * a + w * b) * 4).astype(int)
        cv2.circle(out, (int(x), int(y)), 8, (0, 0, 0), -1, cv2.LINE_AA, shift=2)
        cv2.circle(out, (int(x), int(y)), 4, (255, 255, 255), -1, cv2.LINE_AA, shift=2)
