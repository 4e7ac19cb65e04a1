"""A picture of a clip's augmentation analysis, like the paper's Fig. 5: the correspondence trails,
their smooth sections, and the sections the H-filter chose, over the reference frame."""

from __future__ import annotations

import cv2
import numpy as np

from ..render.text import halo_text
from .model import SectionSet, Selection, TrailSet

_SHIFT = 2  # fractional bits for cv2 drawing


def _poly(img, pts, color, width):
    p = np.round(np.asarray(pts, np.float64) * (1 << _SHIFT)).astype(np.int32).reshape(-1, 1, 2)
    cv2.polylines(img, [p], False, color, width, cv2.LINE_AA, shift=_SHIFT)


def _palette(i: int) -> tuple[int, int, int]:
    hue = (i * 47) % 180   # well-separated hues, deterministic
    bgr = cv2.cvtColor(np.uint8([[[hue, 200, 255]]]), cv2.COLOR_HSV2RGB)[0, 0]
    return tuple(int(v) for v in bgr)


def _label(img, text):
    halo_text(img, text, (10, 24), 0.6)


def draw_sections(background: np.ndarray, trails: TrailSet, sections: SectionSet,
                  selection: Selection) -> np.ndarray:
    """Three panels side by side over the dimmed ``background`` (the camera reference frame):
    every trail (grey), every smooth section (one colour each, break points dotted), and the
    chosen sections (white, numbered in the order the H-filter added them).

    Parameters
    ----------
    background : (H, W, 3) uint8 RGB in compensated coordinates (the reference frame).

    Returns
    -------
    (H, 3 W, 3) uint8 RGB.
    """
    base = (np.asarray(background, np.float32) * 0.45).astype(np.uint8)
    a, b, c = base.copy(), base.copy(), base.copy()
    for tr in trails.trails:
        _poly(a, tr.points, (170, 170, 170), 1)
    for i, sec in enumerate(sections.sections):
        col = _palette(i)
        _poly(b, sec.curve, col, 2)
        for end in (sec.curve[0], sec.curve[-1]):
            cv2.circle(b, (int(round(end[0])), int(round(end[1]))), 2, col, -1, cv2.LINE_AA)
    for k, sec in enumerate(selection.sections):
        _poly(c, sec.curve, (255, 255, 255), 2)
        if k < 30:
            x, y = sec.curve[len(sec.curve) // 2]
            halo_text(c, str(k + 1), (int(x) + 3, int(y) - 3), 0.9, (255, 220, 80), halo=1,
                      font=cv2.FONT_HERSHEY_PLAIN)
    _label(a, f"trails ({len(trails.trails)})")
    _label(b, f"smooth sections ({len(sections.sections)})")
    _label(c, f"chosen by the H-filter ({len(selection.sections)})")
    return np.concatenate([a, b, c], axis=1)
