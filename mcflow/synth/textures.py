"""Textures for synthetic scenes: the static world plane and the feature patterns.

The world is a muted (low-saturation) clutter of rectangles, discs, triangles and lines, rich in
corners so that Harris + RANSAC can estimate the camera. Features are strongly saturated with a
distinct hue, and carry an asymmetric internal pattern (bands, stripes, spots) so that rotation
is observable. Feature *shape* is never taken from these textures: coverage comes from an
analytic signed distance (see :func:`shape_sdf`), which keeps the ground truth sub-pixel exact.
"""

from __future__ import annotations

import colorsys

import cv2
import numpy as np

# Fixed-point fractional bits for cv2 drawing: sub-pixel positions with LINE_AA.
_SHIFT = 4
_ONE = 1 << _SHIFT
# Texture samples per feature-local pixel (the pattern is sampled with bilinear interpolation).
TEX_SCALE = 4


def hsv_rgb(h: float, s: float, v: float) -> tuple[float, float, float]:
    """RGB in [0, 255] from hue (degrees), saturation and value in [0, 1]."""
    r, g, b = colorsys.hsv_to_rgb((h % 360.0) / 360.0, s, v)
    return (255.0 * r, 255.0 * g, 255.0 * b)


def _fix(pts: np.ndarray) -> np.ndarray:
    """Float pixel coordinates -> int32 fixed point for cv2 drawing with ``shift=_SHIFT``."""
    return np.round(np.asarray(pts, np.float64) * _ONE).astype(np.int32)


def shape_sdf(shape: str, size: float, corner: float, lx: np.ndarray, ly: np.ndarray) -> np.ndarray:
    """Signed distance to a centred feature shape, in feature-local pixels (negative inside).

    Parameters
    ----------
    shape : ``"disc"`` (radius ``size``) or ``"box"`` (square of half side ``size`` with rounded
        corners of radius ``corner``).
    lx, ly : arrays (broadcastable) of feature-local coordinates, pixels of the frame-0 reference
        frame, centred on the shape's centroid and aligned with its axes.
    """
    if shape == "disc":
        return np.hypot(lx, ly) - size
    if shape == "box":
        inner = size - corner
        qx = np.abs(lx) - inner
        qy = np.abs(ly) - inner
        outside = np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0))
        return outside + np.minimum(np.maximum(qx, qy), 0.0) - corner
    raise ValueError(f"unknown feature shape {shape!r}")


def bounding_radius(shape: str, size: float, corner: float) -> float:
    """Radius of the smallest centred disc containing the shape (feature-local pixels)."""
    if shape == "disc":
        return float(size)
    return float(np.sqrt(2.0) * (size - corner) + corner)


def drawn_outline(f, pose, rng: np.random.Generator) -> np.ndarray:
    """(N, 2) float32 outline of feature spec ``f`` at ``pose`` (cx, cy, theta, s), a little larger
    than the feature, as a user would draw it: star-shaped about the centroid, N = 16 (disc) or 20,
    with a margin of 12-22% of its size (+2 px) drawn from ``rng``."""
    n = 16 if f.shape == "disc" else 20
    ang = 2 * np.pi * (np.arange(n) + rng.uniform(-0.2, 0.2, n)) / n
    margin = f.size * rng.uniform(0.12, 0.22, n) + 2.0
    ux, uy = np.cos(ang), np.sin(ang)
    # Radius where the signed distance along each ray equals the margin (it is monotonic along rays
    # of a convex shape from its centre): bisection.
    lo, hi = np.zeros(n), np.full(n, bounding_radius(f.shape, f.size, f.corner) + margin.max() + 1)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        inside = shape_sdf(f.shape, f.size, f.corner, mid * ux, mid * uy) < margin
        lo, hi = np.where(inside, mid, lo), np.where(inside, hi, mid)
    rho = 0.5 * (lo + hi)
    cx, cy, theta, _ = pose
    a = f.orient0 + theta
    px = cx + rho * (np.cos(a) * ux - np.sin(a) * uy)
    py = cy + rho * (np.sin(a) * ux + np.cos(a) * uy)
    return np.stack([px, py], axis=1).astype(np.float32)


def _hsv_rgb_many(h: np.ndarray, s: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(n,) hue (degrees), saturation, value -> (n, 3) RGB in [0, 255]."""
    hsv = np.stack([h % 360.0, s, v], axis=1).astype(np.float32)[:, None, :]
    return 255.0 * cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)[:, 0, :].astype(np.float64)


def _tile_shapes(seed: int, stream: int, layer: int, ti: int, tj: int, tile: float, unit: float) -> list[tuple]:
    """Clutter primitives of one world tile, as ``(kind, points, thickness, rgb)``.

    The world is an unbounded grid of square tiles, each seeded by its own index, so any canvas
    (whatever the camera path) sees the same world where canvases overlap.
    """
    rng = np.random.default_rng(np.random.SeedSequence([seed, stream, layer, ti + 2**20, tj + 2**20]))
    x0, y0 = ti * tile, tj * tile
    if layer == 0:
        # Large muted patches: low-frequency variation.
        n = int(rng.integers(1, 4))
        kinds = np.zeros(n, int)
        size = rng.uniform(0.06, 0.18, n) * unit
        val = rng.uniform(0.3, 0.75, n)
    else:
        n = int(rng.poisson(tile * tile / (0.045 * unit) ** 2 / 2.5))
        kinds = rng.choice(4, n, p=[0.45, 0.2, 0.2, 0.15])
        size = rng.uniform(0.008, 0.04, n) * unit + 1.5
        val = rng.uniform(0.22, 0.9, n)
    centre = np.stack([x0 + tile * rng.random(n), y0 + tile * rng.random(n)], axis=1)
    aspect = rng.uniform(0.5, 1.6, (n, 2))
    angle = rng.uniform(0, np.pi, n)
    tri_ang = rng.uniform(0, 2 * np.pi, (n, 1)) + np.array([0.0, 2.1, 4.2]) + rng.uniform(-0.4, 0.4, (n, 3))
    tri_rad = rng.uniform(0.7, 1.6, (n, 3))
    thick = rng.integers(1, 3, n)
    line_val = rng.uniform(0.1, 0.95, n)
    rgb = _hsv_rgb_many(rng.uniform(0, 360, n), rng.uniform(0.03, 0.32, n), np.where(kinds == 3, line_val, val))
    out: list[tuple] = []
    for k in range(n):
        c, sz, col = centre[k], size[k], tuple(rgb[k])
        if kinds[k] == 0:
            half = sz * (aspect[k] if layer else np.array([1.0, rng.uniform(0.4, 1.0)]))
            out.append(("poly", _rect_corners(c, half, angle[k]), 0, col))
        elif kinds[k] == 1:
            out.append(("disc", np.array([c - sz, c + sz]), 0, col))
        elif kinds[k] == 2:
            r = sz * tri_rad[k]
            out.append(("poly", np.stack([c[0] + r * np.cos(tri_ang[k]), c[1] + r * np.sin(tri_ang[k])], 1), 0, col))
        else:
            d = 2.5 * sz * np.array([np.cos(angle[k]), np.sin(angle[k])])
            out.append(("line", np.array([c - d, c + d]), int(thick[k]), col))
    return out


def _rect_corners(c, half, angle) -> np.ndarray:
    ca, sa = np.cos(angle), np.sin(angle)
    local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], np.float64) * half
    rot = np.array([[ca, -sa], [sa, ca]])
    return local @ rot.T + np.asarray(c, np.float64)


def render_world(
    seed: int,
    stream: int,
    unit: float,
    origin: tuple[float, float],
    size: tuple[int, int],
    *,
    base: tuple[float, float, float],
    floor_y: float | None = None,
    pivot: tuple[float, float] | None = None,
) -> np.ndarray:
    """Rasterise the seeded world plane onto a canvas.

    Parameters
    ----------
    seed, stream : seed of the world and the random stream reserved for it.
    unit : length unit of the clutter (pixels; the view's smaller side).
    origin : world (= reference-frame) coordinates (x, y) of canvas pixel (0, 0).
    size : canvas (width, height) in pixels.
    base : background RGB colour.
    floor_y : world y of the floor's top edge (bounce scenes); everything below is floor.
    pivot : world (x, y) of a pendulum pivot; a mount is drawn there.

    Returns
    -------
    (h, w, 3) uint8 RGB canvas; the same world pixels for any origin and size.
    """
    w, h = size
    ox, oy = origin
    canvas = np.empty((h, w, 3), np.uint8)
    canvas[:] = np.round(base).astype(np.uint8)
    off = np.array([ox, oy], np.float64)
    tile = 0.5 * unit
    # Shapes reach at most ~0.4 unit from their tile's edge: one tile of margin suffices.
    ti0, ti1 = int(np.floor(ox / tile)) - 1, int(np.floor((ox + w) / tile)) + 1
    tj0, tj1 = int(np.floor(oy / tile)) - 1, int(np.floor((oy + h) / tile)) + 1
    for layer in (0, 1):
        for tj in range(tj0, tj1 + 1):
            for ti in range(ti0, ti1 + 1):
                for kind, pts, thick, col in _tile_shapes(seed, stream, layer, ti, tj, tile, unit):
                    lo, hi = pts.min(axis=0), pts.max(axis=0)
                    if hi[0] < ox - 3 or lo[0] > ox + w + 3 or hi[1] < oy - 3 or lo[1] > oy + h + 3:
                        continue
                    if kind == "disc":
                        centre = tuple(int(v) for v in _fix(0.5 * (lo + hi) - off))
                        cv2.circle(canvas, centre, int(round(0.5 * (hi[0] - lo[0]) * _ONE)), col, -1,
                                   cv2.LINE_AA, _SHIFT)
                    elif kind == "line":
                        p0, p1 = (tuple(int(v) for v in q) for q in _fix(pts - off))
                        cv2.line(canvas, p0, p1, col, thick, cv2.LINE_AA, _SHIFT)
                    else:
                        cv2.fillPoly(canvas, [_fix(pts - off)], col, cv2.LINE_AA, _SHIFT)
    if floor_y is not None:
        _draw_floor(canvas, floor_y - oy, ox, unit, seed, stream)
    if pivot is not None:
        _draw_mount(canvas, (pivot[0] - ox, pivot[1] - oy), unit)
    # A slight blur: real optics, and it keeps bilinear resampling of the world well behaved.
    return cv2.GaussianBlur(canvas, (0, 0), 0.6)


def _draw_floor(canvas: np.ndarray, y0: float, ox: float, unit: float, seed: int, stream: int) -> None:
    """Plank floor below canvas row ``y0``; planks are anchored to world x so that the floor is
    part of the static world (the same whatever the canvas), and their joints give corners."""
    h, w = canvas.shape[:2]
    if y0 >= h:
        return
    top = max(y0, -2.0)
    poly = np.array([[-2, top], [w + 2, top], [w + 2, h + 2], [-2, h + 2]], np.float64)
    cv2.fillPoly(canvas, [_fix(poly)], hsv_rgb(30, 0.3, 0.42), cv2.LINE_AA, _SHIFT)
    plank_h = max(4.0, 0.04 * unit)
    plank_w = max(12.0, 0.3 * unit)
    row, y = 0, y0
    while y < h:
        stagger = (row * 0.37 % 1.0) * plank_w
        first = int(np.floor((ox - stagger) / plank_w))
        last = int(np.floor((ox + w - stagger) / plank_w))
        for ix in range(first, last + 1):
            rng = np.random.default_rng(np.random.SeedSequence([seed, stream, 7, row, ix + 2**20]))
            x = ix * plank_w + stagger - ox
            quad = np.array([[x + 1, y + 1], [x + plank_w - 1, y + 1],
                             [x + plank_w - 1, y + plank_h - 1], [x + 1, y + plank_h - 1]])
            cv2.fillPoly(canvas, [_fix(quad)], hsv_rgb(25 + 10 * rng.random(), 0.28, 0.36 + 0.12 * rng.random()),
                         cv2.LINE_AA, _SHIFT)
            for _ in range(2):
                k = np.array([x + rng.uniform(3, plank_w - 3), y + rng.uniform(1, plank_h - 1)])
                cv2.circle(canvas, tuple(int(q) for q in _fix(k)), int(_ONE * rng.uniform(0.8, 1.8)),
                           hsv_rgb(20, 0.3, 0.25), -1, cv2.LINE_AA, _SHIFT)
        y += plank_h
        row += 1
    p0, p1 = (tuple(int(v) for v in q) for q in _fix(np.array([[-2, y0], [w + 2, y0]])))
    cv2.line(canvas, p0, p1, hsv_rgb(35, 0.15, 0.85), 1, cv2.LINE_AA, _SHIFT)


def _draw_mount(canvas: np.ndarray, pivot: tuple[float, float], unit: int) -> None:
    half_w, half_h = 0.05 * unit, 0.012 * unit + 1
    bar = np.array([[pivot[0] - half_w, pivot[1] - 2 * half_h], [pivot[0] + half_w, pivot[1] - 2 * half_h],
                    [pivot[0] + half_w, pivot[1]], [pivot[0] - half_w, pivot[1]]])
    cv2.fillPoly(canvas, [_fix(bar)], (45, 45, 50), cv2.LINE_AA, _SHIFT)
    cv2.circle(canvas, tuple(int(q) for q in _fix(np.asarray(pivot))), int(_ONE * (half_h + 1)),
               (70, 70, 75), -1, cv2.LINE_AA, _SHIFT)


def feature_texture(pattern: str, size: float, corner: float, hues: tuple[float, float, float],
                    seed_seq: np.random.SeedSequence) -> np.ndarray:
    """Colour pattern of one feature, sampled at ``TEX_SCALE`` texels per feature-local pixel.

    Parameters
    ----------
    pattern : ``"ball"`` (a band through the centre plus off-centre spots) or ``"box"``
        (diagonal stripes plus a corner spot). Both lack rotational symmetry.
    size, corner : shape size (see :func:`shape_sdf`), feature-local pixels.
    hues : base, secondary and accent hues in degrees.

    Returns
    -------
    (n, n, 3) float32 RGB in [0, 255]; texel (i, j) sits at local
    ``((j - c) / TEX_SCALE, (i - c) / TEX_SCALE)`` with ``c = (n - 1) / 2``.
    """
    rng = np.random.default_rng(seed_seq)
    extent = bounding_radius("box" if pattern == "box" else "disc", size, corner) + 3.0
    n = int(np.ceil(2 * extent * TEX_SCALE)) | 1
    c = (n - 1) / 2.0
    tex = np.empty((n, n, 3), np.uint8)
    base, second, accent = hues
    tex[:] = np.round(hsv_rgb(base, 0.88, 0.92)).astype(np.uint8)

    def to_tex(pts):
        return _fix(np.asarray(pts, np.float64) * TEX_SCALE + c)

    big = 2.0 * extent
    if pattern == "ball":
        band = 0.2 * size
        quad = np.array([[-big, -band], [big, -band], [big, band], [-big, band]])
        cv2.fillPoly(tex, [to_tex(quad)], hsv_rgb(second, 0.85, 0.95), cv2.LINE_AA, _SHIFT)
        n_spots = 3
        for k in range(n_spots):
            ang = 2 * np.pi * k / n_spots + rng.uniform(-0.5, 0.5) + 0.6
            rad = size * rng.uniform(0.45, 0.65)
            p = np.array([rad * np.cos(ang), rad * np.sin(ang)])
            r = size * rng.uniform(0.13, 0.2) * (1.4 if k == 0 else 1.0)
            cv2.circle(tex, tuple(int(q) for q in to_tex(p)), int(r * TEX_SCALE * _ONE),
                       hsv_rgb(accent, 0.8, 0.62), -1, cv2.LINE_AA, _SHIFT)
    else:
        pitch = 0.5 * size
        width = 0.16 * size
        d = np.array([1.0, 1.0]) / np.sqrt(2.0)
        e = np.array([-d[1], d[0]])
        for k in (-2, -1, 0, 1):
            mid = (k + 0.5) * pitch * d
            quad = np.array([mid - width * d - big * e, mid + width * d - big * e,
                             mid + width * d + big * e, mid - width * d + big * e])
            cv2.fillPoly(tex, [to_tex(quad)], hsv_rgb(second, 0.85, 0.95), cv2.LINE_AA, _SHIFT)
        spot = np.array([-0.55, -0.55]) * size + rng.uniform(-0.05, 0.05, 2) * size
        cv2.circle(tex, tuple(int(q) for q in to_tex(spot)), int(0.22 * size * TEX_SCALE * _ONE),
                   hsv_rgb(accent, 0.8, 0.6), -1, cv2.LINE_AA, _SHIFT)
    # Pre-filter so that minification by ~TEX_SCALE under bilinear sampling does not alias.
    return cv2.GaussianBlur(tex.astype(np.float32), (0, 0), 0.45 * TEX_SCALE)
