"""Labels on diagnostic pictures: text drawn once, with a dark halo round it, readable over any
frame.

OpenCV's Hershey fonts space their glyphs by the stroke thickness, so the usual halo (the text
again, thicker, underneath) lands a little to the side of the text and reads double ("trails
(410))"). Here the text is drawn once into a coverage mask; the halo is that mask grown by a few
pixels, so both share every glyph's place.
"""

from __future__ import annotations

import cv2
import numpy as np

FONT = cv2.FONT_HERSHEY_SIMPLEX


def halo_text(img: np.ndarray, text: str, org: tuple[int, int], scale: float = 0.5,
              colour=(255, 255, 255), *, halo: int = 2, halo_colour=(0, 0, 0), thickness: int = 1,
              font: int = FONT) -> np.ndarray:
    """Draw ``text`` on ``img`` (H, W, 3 uint8, changed in place and returned) with its baseline's
    left end at ``org``, in ``colour``, ringed ``halo`` px wide in ``halo_colour``."""
    (tw, th), base = cv2.getTextSize(text, font, scale, thickness)
    pad = halo + thickness + 2
    h, w = img.shape[:2]
    x, y = int(org[0]), int(org[1])
    x0, y0 = max(x - pad, 0), max(y - th - pad, 0)
    x1, y1 = min(x + tw + pad, w), min(y + base + pad, h)
    if x1 <= x0 or y1 <= y0:
        return img
    ink = np.zeros((y1 - y0, x1 - x0), np.uint8)
    cv2.putText(ink, text, (x - x0, y - y0), font, scale, 255, thickness, cv2.LINE_AA)
    ring = cv2.dilate(ink, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * halo + 1, 2 * halo + 1)))
    region = img[y0:y1, x0:x1].astype(np.float32)
    for mask, c in ((ring, halo_colour), (ink, colour)):
        a = mask[..., None].astype(np.float32) / 255.0
        region = region * (1.0 - a) + np.asarray(c, np.float32)[: region.shape[2]] * a
    img[y0:y1, x0:x1] = np.clip(np.rint(region), 0, 255).astype(np.uint8)
    return img
