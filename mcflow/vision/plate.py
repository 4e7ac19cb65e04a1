"""The background plate of every frame (paper Sec. 4.4): each frame with its tracked features removed.

A feature's region (its mask, dilated by a margin) is filled from the neighbouring frames
t+1, t-1, t+2, t-2, ... in alternation, through the camera homographies, taking only what each
shows of the static world (off every feature there); what no frame within ``reach`` shows is
inpainted, and its share is reported.

Per pixel that alternation takes the frame *nearest in time* that shows the world point behind it
(the later one on a tie). :func:`fill_plates` finds it for every frame in two sweeps over the clip,
each keeping one *mosaic* of the world: the forward sweep remembers, per world pixel, the colour
the latest frame so far showed there and when; the backward sweep the same from the end. A frame's
hole reads both and takes the nearer. Every frame is warped into each mosaic once, so the time per
frame and the memory (two mosaics, a block of frames) do not grow with the clip; the mosaic is
sampled at ``scale`` times the reference's pixels so the second resampling adds little blur.
"""

from __future__ import annotations

import os
import tempfile
import zlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import cv2
import numpy as np

NONE = np.iinfo(np.uint16).max   # "no frame showed it" as an age
MAX_MOSAIC_PX = 24_000_000       # a mosaic larger than this is sampled coarser (a wild camera path)


@dataclass(frozen=True)
class Patch:
    """What the plate of one frame changes: the hole's box ``(x0, y0)`` + ``mask.shape`` and its pixels."""

    x0: int
    y0: int
    mask: np.ndarray     # (h, w) bool, the hole inside the box
    pixels: np.ndarray   # (h, w, 3) uint8, the plate there
    inpainted: int       # hole pixels no other frame showed within reach
    reach_used: int = 0  # the farthest frame (in frames from this one) a pixel was taken from


EMPTY = Patch(0, 0, np.zeros((0, 0), bool), np.zeros((0, 0, 3), np.uint8), 0)


def apply_patch(frame: np.ndarray, patch: Patch) -> np.ndarray:
    """``frame`` (not modified) with ``patch`` pasted in."""
    out = np.array(frame, copy=True)
    h, w = patch.mask.shape
    if h and w:
        region = out[patch.y0:patch.y0 + h, patch.x0:patch.x0 + w]
        region[patch.mask] = patch.pixels[patch.mask]
    return out


def encode_patch(p: Patch) -> bytes:
    """A patch as bytes (a small header, the mask packed to bits and the hole's pixels, deflated)."""
    h, w = p.mask.shape
    head = np.array([p.x0, p.y0, h, w, p.inpainted, p.reach_used], np.int64).tobytes()
    body = np.packbits(p.mask, axis=None).tobytes() + np.ascontiguousarray(p.pixels[p.mask]).tobytes()
    return b"MCPT1" + head + zlib.compress(body, 1)


def decode_patch(data: bytes) -> Patch:
    """The patch of :func:`encode_patch`'s bytes (``ValueError`` when they are not one)."""
    if data[:5] != b"MCPT1" or len(data) < 53:
        raise ValueError("not a stored plate patch")
    x0, y0, h, w, inpainted, used = (int(v) for v in np.frombuffer(data[5:53], np.int64))
    try:
        body = zlib.decompress(data[53:])
    except zlib.error as e:
        raise ValueError(f"a stored plate patch is damaged: {e}") from None
    nbits = (h * w + 7) // 8
    mask = np.unpackbits(np.frombuffer(body[:nbits], np.uint8), count=h * w).reshape(h, w).astype(bool)
    vals = np.frombuffer(body[nbits:], np.uint8)
    if vals.size != 3 * int(mask.sum()):
        raise ValueError("a stored plate patch is damaged: wrong size")
    pixels = np.zeros((h, w, 3), np.uint8)
    pixels[mask] = vals.reshape(-1, 3)
    return Patch(x0, y0, mask, pixels, inpainted, used)


def hole_of(features: np.ndarray, margin: int) -> np.ndarray:
    """(H, W) bool: the features' pixels grown by ``margin`` (the region a plate fills)."""
    m = np.asarray(features, bool).astype(np.uint8)
    if margin > 0:
        m = cv2.dilate(m, np.ones((2 * margin + 1, 2 * margin + 1), np.uint8))
    return m.astype(bool)


def _box(mask: np.ndarray) -> tuple[int, int, int, int] | None:
    ys, xs = np.nonzero(mask)
    if len(xs) == 0:
        return None
    return int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1


def _corners(box) -> np.ndarray:
    x0, y0, x1, y1 = box
    return np.array([[x0, y0, 1], [x1, y0, 1], [x1, y1, 1], [x0, y1, 1]], np.float64)


def _project(m: np.ndarray, pts: np.ndarray) -> np.ndarray | None:
    p = pts @ np.asarray(m, np.float64).T
    if np.any(np.abs(p[:, 2]) < 1e-9) or not np.all(np.isfinite(p)):
        return None
    return p[:, :2] / p[:, 2:]


def _sub_box(m: np.ndarray, box, size: tuple[int, int], pad: int) -> tuple[int, int, int, int] | None:
    """The box (in the target of ``m``) that ``box`` of its source lands in, grown by ``pad`` and cut
    to ``size`` (w, h); None when it misses."""
    xy = _project(m, _corners(box))
    if xy is None:
        return 0, 0, size[0], size[1]
    x0, y0 = int(np.floor(xy[:, 0].min())) - pad, int(np.floor(xy[:, 1].min())) - pad
    x1, y1 = int(np.ceil(xy[:, 0].max())) + pad + 1, int(np.ceil(xy[:, 1].max())) + pad + 1
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, size[0]), min(y1, size[1])
    return (x0, y0, x1, y1) if x1 > x0 and y1 > y0 else None


def _shift(x: float, y: float) -> np.ndarray:
    return np.array([[1.0, 0, x], [0, 1.0, y], [0, 0, 1.0]])


class Mosaic:
    """The world as the frames swept so far showed it: per world pixel a colour and the frame index."""

    def __init__(self, world: tuple[float, float, float, float]):
        """``world`` = (x0, y0, x1, y1): the extent in reference pixels."""
        x0, y0, x1, y1 = (float(v) for v in world)
        area = max((x1 - x0) * (y1 - y0), 1.0)
        self.scale = float(min(2.0, np.sqrt(MAX_MOSAIC_PX / area)))
        self.size = (max(1, int(np.ceil((x1 - x0) * self.scale))), max(1, int(np.ceil((y1 - y0) * self.scale))))
        s = self.scale
        self.C = np.array([[s, 0, -s * x0], [0, s, -s * y0], [0, 0, 1.0]])
        self.rgb = np.zeros((self.size[1], self.size[0], 4), np.uint8)   # RGB + a pad byte: one word a pixel
        self.when = np.full((self.size[1], self.size[0]), -1.0, np.float32)

    def look(self, t: int, hom_t: np.ndarray, box) -> tuple[np.ndarray, np.ndarray]:
        """What the mosaic holds behind ``box`` of frame ``t``: (h, w, 3) colour and (h, w) age in
        frames (``NONE`` where nothing was seen)."""
        x0, y0, x1, y1 = box
        bw, bh = x1 - x0, y1 - y0
        none = (np.zeros((bh, bw, 3), np.uint8), np.full((bh, bw), NONE, np.uint16))
        m = self.C @ hom_t                                   # frame t -> mosaic
        sub = _sub_box(m, box, self.size, 3)
        if sub is None:
            return none
        sx0, sy0, sx1, sy1 = sub
        seen = (self.when[sy0:sy1, sx0:sx1] >= 0).astype(np.uint8)
        if not seen.any():
            return none
        # a colour is read bilinearly: only where all four taps were seen
        seen = cv2.erode(seen, np.ones((3, 3), np.uint8), borderValue=0)
        into = _shift(-sx0, -sy0) @ m @ _shift(x0, y0)   # box -> sub-mosaic (an inverse map)
        flags = cv2.WARP_INVERSE_MAP
        rgb = cv2.warpPerspective(self.rgb[sy0:sy1, sx0:sx1], into, (bw, bh), flags=cv2.INTER_LINEAR | flags,
                                  borderMode=cv2.BORDER_REPLICATE)[..., :3]
        when = cv2.warpPerspective(self.when[sy0:sy1, sx0:sx1], into, (bw, bh), flags=cv2.INTER_NEAREST | flags,
                                   borderValue=-1.0)
        ok = cv2.warpPerspective(seen, into, (bw, bh), flags=cv2.INTER_NEAREST | flags, borderValue=0).astype(bool)
        ok &= when >= 0
        age = np.where(ok, np.abs(t - when), NONE).clip(0, NONE).astype(np.uint16)
        return rgb, age

    def add(self, t: int, frame: np.ndarray, hom_t: np.ndarray, usable: np.ndarray) -> None:
        """Frame ``t``'s ``usable`` pixels (static world, off every feature) into the mosaic."""
        h, w = usable.shape
        m = self.C @ hom_t
        sub = _sub_box(m, (0, 0, w, h), self.size, 2)
        if sub is None or not usable.any():
            return
        sx0, sy0, sx1, sy1 = sub
        into = _shift(-sx0, -sy0) @ m
        out = (sx1 - sx0, sy1 - sy0)
        ok = cv2.warpPerspective(usable.astype(np.uint8), into, out, flags=cv2.INTER_NEAREST, borderValue=0)
        ok = ok.view(bool)
        col = cv2.warpPerspective(cv2.cvtColor(np.ascontiguousarray(frame), cv2.COLOR_RGB2RGBA), into, out,
                                  flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        # a masked copy of whole pixels as 32-bit words (no gather, no per-channel broadcast)
        np.copyto(self.rgb.view(np.uint32)[sy0:sy1, sx0:sx1, 0], col.view(np.uint32)[..., 0], where=ok)
        np.copyto(self.when[sy0:sy1, sx0:sx1], np.float32(t), where=ok)


def usable_of(hole: np.ndarray) -> np.ndarray:
    """Where a frame shows the static world for others: off its hole, one pixel in from the hole and
    the frame's edge (so bilinear taps stay usable)."""
    return cv2.erode((~hole).astype(np.uint8), np.ones((3, 3), np.uint8), borderValue=0).astype(bool)


def backwards(get: Callable[[int], np.ndarray], n: int, block: int = 24) -> Iterator[tuple[int, np.ndarray]]:
    """``(t, get(t))`` for t = n-1 .. 0, each block of frames read forwards (a video decodes forwards)."""
    for end in range(n, 0, -block):
        start = max(0, end - block)
        chunk = [np.asarray(get(k)) for k in range(start, end)]
        for k in range(end - 1, start - 1, -1):
            yield k, chunk[k - start]
            chunk[k - start] = None


def fill_plates(get: Callable[[int], np.ndarray], n: int, homographies: np.ndarray,
                features_at: Callable[[int], np.ndarray], *, margin: int = 2, reach: int | None = None,
                progress: Callable[[int], None] | None = None) -> Iterator[tuple[int, Patch]]:
    """The plate of every frame, as ``(t, patch)`` (in the order t = n-1 .. 0).

    Parameters
    ----------
    get : ``k -> (H, W, 3) uint8`` frame ``k`` (read in order, forwards then in blocks backwards).
    n : number of frames.
    homographies : (n, 3, 3) frame-k image pixels -> reference pixels (the camera's output).
    features_at : ``k -> (H, W) bool``, where frame ``k`` shows any tracked feature.
    margin : pixels each feature region grows by (its anti-aliased edge, blur along its motion).
    reach : take nothing from frames farther than this (default: the whole clip).
    progress : called with 1 per frame of each sweep (2n calls in all).
    """
    hom = np.asarray(homographies, np.float64)
    reach = min(n if reach is None else int(reach), int(NONE) - 1)
    tick = progress or (lambda k: None)
    holes = [_box(hole_of(features_at(t), margin)) for t in range(n)]
    if not any(b is not None for b in holes):
        for t in range(n - 1, -1, -1):
            tick(2)
            yield t, EMPTY
        return
    world = _world(hom, holes)
    with tempfile.TemporaryDirectory(prefix="mcflow-plate-") as tmp:
        past = Mosaic(world)
        for t in range(n):                       # forward: what the frames before t showed
            frame = np.asarray(get(t))
            hole = hole_of(features_at(t), margin)
            if holes[t] is not None:
                x0, y0, x1, y1 = holes[t]
                rgb, age = past.look(t, hom[t], holes[t])
                sel = hole[y0:y1, x0:x1]
                with open(os.path.join(tmp, f"{t}"), "wb") as f:
                    f.write(zlib.compress(rgb[sel].tobytes() + age[sel].tobytes(), 1))
            past.add(t, frame, hom[t], usable_of(hole))
            tick(1)
        del past
        future = Mosaic(world)
        for t, frame in backwards(get, n):       # backward: the frames after t, then choose
            hole = hole_of(features_at(t), margin)
            patch = EMPTY
            if holes[t] is not None:
                patch = _choose(t, frame, hole, holes[t], future.look(t, hom[t], holes[t]),
                                os.path.join(tmp, f"{t}"), reach)
            future.add(t, frame, hom[t], usable_of(hole))
            tick(1)
            yield t, patch


def _world(hom: np.ndarray, holes) -> tuple[float, float, float, float]:
    """The reference-pixel box every hole lands in (the mosaics' extent)."""
    pts = []
    for t, b in enumerate(holes):
        if b is not None:
            xy = _project(hom[t], _corners(b))
            if xy is not None:
                pts.append(xy)
    xy = np.concatenate(pts) if pts else np.zeros((1, 2))
    lo, hi = np.floor(xy.min(axis=0)) - 4, np.ceil(xy.max(axis=0)) + 4
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def _choose(t, frame, hole, box, future, past_file, reach) -> Patch:
    """Frame ``t``'s patch: each hole pixel from the nearer of the two sweeps (the later on a tie),
    inpainted where neither saw it within ``reach``."""
    x0, y0, x1, y1 = box
    sel = hole[y0:y1, x0:x1]
    k = int(sel.sum())
    with open(past_file, "rb") as f:
        raw = zlib.decompress(f.read())
    p_rgb = np.frombuffer(raw[:3 * k], np.uint8).reshape(k, 3)
    p_age = np.frombuffer(raw[3 * k:], np.uint16)
    f_rgb, f_age = future[0][sel], future[1][sel]
    use_f = f_age <= p_age
    age = np.where(use_f, f_age, p_age)
    rgb = np.where(use_f[:, None], f_rgb, p_rgb)
    missing = age > reach
    image = frame[y0:y1, x0:x1].copy()
    image[sel] = rgb
    used = int(age[~missing].max()) if (~missing).any() else 0
    if missing.any():
        # inpainted with the frame round the box, so the fill sees what borders the hole
        g = 8
        H, W = frame.shape[:2]
        gx0, gy0, gx1, gy1 = max(x0 - g, 0), max(y0 - g, 0), min(x1 + g, W), min(y1 + g, H)
        big = frame[gy0:gy1, gx0:gx1].copy()
        big[y0 - gy0:y1 - gy0, x0 - gx0:x1 - gx0] = image
        todo = np.zeros(big.shape[:2], np.uint8)
        inner = np.zeros(sel.shape, np.uint8)
        inner[sel] = missing.astype(np.uint8)
        todo[y0 - gy0:y1 - gy0, x0 - gx0:x1 - gx0] = inner
        big = cv2.inpaint(big, todo, 3, cv2.INPAINT_TELEA)
        image = big[y0 - gy0:y1 - gy0, x0 - gx0:x1 - gx0]
    return Patch(x0, y0, sel.copy(), np.where(sel[..., None], image, 0).astype(np.uint8), int(missing.sum()), used)


SWEEP_STEP = 2.0     # px between the outlines a moving feature's sweep is filled with


def feature_mask(tracks, t: int, size: tuple[int, int]) -> np.ndarray:
    """(H, W) bool: where frame ``t`` shows any tracked feature (:func:`swept_mask` of each)."""
    out = np.zeros((size[1], size[0]), bool)
    for ft in tracks.features.values():
        out |= swept_mask(ft, t, tracks.homographies, size)
    return out


def swept_mask(ft, t: int, homographies: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """(H, W) bool: where frame ``t`` shows feature ``ft``: its contour in ``t``'s pixels, swept
    over the frame's exposure (half a frame either side at most, on its image path to the
    neighbouring frames' outlines), so a fast feature's motion blur is part of it. Empty where the
    feature is lost; a lost neighbour adds no sweep."""
    from .polygons import polygon_mask

    out = np.zeros((size[1], size[0]), bool)
    hom = np.asarray(homographies, np.float64)
    n = min(len(ft), len(hom))
    if t >= n or ft.lost[t]:
        return out
    here = np.asarray(ft.contour(t, hom[t]), np.float64)
    out |= np.asarray(polygon_mask(here, size), bool)
    for k in (t - 1, t + 1):
        if not 0 <= k < n or ft.lost[k]:
            continue
        there = np.asarray(ft.contour(k, hom[k]), np.float64)
        reach = 0.5 * float(np.max(np.hypot(*(there - here).T)))
        if not np.isfinite(reach):
            continue
        steps = min(int(np.ceil(reach / SWEEP_STEP)), 32)
        for j in range(1, steps + 1):
            out |= np.asarray(polygon_mask(here + (0.5 * j / steps) * (there - here), size), bool)
    return out
