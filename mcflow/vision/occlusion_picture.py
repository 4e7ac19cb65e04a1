"""A picture of occlusion handling, like the paper's Fig. 9: for a few frames, the frame, its
background plate, and the frame with what stood in front of the features (this frame's template,
blue) and the occlusion buffer (what is remembered, red)."""

from __future__ import annotations

import cv2
import numpy as np

from ..render.text import halo_text

TILE_WIDTH = 320     # px per tile


def pick_frames(occlusion, count: int) -> list[int]:
    """``count`` frames spread over those where a template was found (else over the clip)."""
    n = len(next(iter(occlusion.front.values()))) if occlusion.front else 0
    found = [t for t in range(n) if any(not m[t].empty for m in occlusion.front.values())]
    pool = found or list(range(n))
    if not pool:
        return []
    idx = np.unique(np.linspace(0, len(pool) - 1, min(count, len(pool))).round().astype(int))
    return [pool[i] for i in idx]


def _tile(img: np.ndarray, label: str) -> np.ndarray:
    h, w = img.shape[:2]
    out = cv2.resize(img, (TILE_WIDTH, max(1, round(h * TILE_WIDTH / w))), interpolation=cv2.INTER_AREA)
    out = np.ascontiguousarray(out)
    return halo_text(out, label, (6, 16), 0.45)


def occlusion_montage(frames, plates, occlusion, times: list[int]) -> np.ndarray:
    """(H, W, 3) uint8: one row per frame in ``times``: frame, plate, template + buffer."""
    rows = []
    for t in times:
        img = np.asarray(frames.get(t))
        over = img.astype(np.float32)
        front = np.zeros(img.shape[:2], bool)
        held = np.zeros(img.shape[:2], bool)
        for name in occlusion.front:
            front |= occlusion.in_front(name, t)
            h = occlusion.hidden(name, t)
            if h is not None:
                held |= h
        over[held & ~front] = 0.45 * over[held & ~front] + 0.55 * np.array([230, 40, 40])
        over[front] = 0.45 * over[front] + 0.55 * np.array([40, 80, 240])
        rows.append(np.concatenate([_tile(img, f"frame {t}"), _tile(np.asarray(plates.get(t)), "plate"),
                                    _tile(over.astype(np.uint8), "in front (blue), buffer (red)")], axis=1))
    if not rows:
        return np.zeros((16, 3 * TILE_WIDTH, 3), np.uint8)
    return np.concatenate(rows, axis=0)
