"""User outlines: loading, validation and shrink-wrapping (paper Sec. 3.1, ref. [14]).

The user outlines each feature once, in one frame ``F``: as a JSON file
``{"frame": F, "features": {"NAME": [[x, y], ...], ...}}``, as the same structure inline, or as a
label mask PNG (0 background, 1..N feature ids). Every polygon is validated (clear errors naming
the feature) and may then be shrink-wrapped onto the feature's edge with GrabCut.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

_JSON_SHAPE = '{"frame": F, "features": {"NAME": [[x, y], ...], ...}}'
_MASK_SUFFIXES = (".png", ".tif", ".tiff", ".bmp")
_SIMPLIFY_RANGE = (24, 64)


class OutlineError(ValueError):
    """A user outline that cannot be used; the message names the feature (and file) and the fix."""


@dataclass(frozen=True)
class Outlines:
    """Validated outlines of every feature in one frame.

    Attributes
    ----------
    frame : int
        The frame ``F`` the outlines were drawn in.
    features : dict[str, (N, 2) float32]
        Closed polygon per feature name (N >= 3, simple, non-zero area), image pixels of ``frame``,
        in the order given by the user.
    """

    frame: int
    features: dict[str, np.ndarray]


# ---------------------------------------------------------------------- geometry helpers
def polygon_area(polygon: np.ndarray) -> float:
    """Signed shoelace area of a closed (N, 2) polygon in px^2 (positive = clockwise on screen)."""
    p = np.asarray(polygon, np.float64).reshape(-1, 2)
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def polygon_mask(polygon: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Rasterise a closed polygon.

    Parameters
    ----------
    polygon : (N, 2) float, image pixels (pixel (row i, col j) has its centre at (j, i)).
    size : (width, height) of the output.

    Returns
    -------
    (height, width) bool, True at pixels whose centre is inside (or on) the polygon.
    """
    w, h = int(size[0]), int(size[1])
    out = np.zeros((h, w), np.uint8)
    p = np.asarray(polygon, np.float64).reshape(-1, 2)
    if len(p) >= 3 and np.isfinite(p).all():
        # 4 fractional bits: sub-pixel vertices rasterise where they are, not rounded to the grid.
        cv2.fillPoly(out, [np.round(p * 16).astype(np.int32)], 1, cv2.LINE_8, 4)
    return out.astype(bool)


def resample_closed(polygon: np.ndarray, n: int) -> np.ndarray:
    """``n`` points at regular arc length along a closed polygon, starting at its first vertex.

    Parameters
    ----------
    polygon : (N, 2) float, N >= 1.
    n : number of output points (>= 1).

    Returns
    -------
    (n, 2) float32 in the polygon's coordinates.
    """
    if n < 1:
        raise ValueError(f"resample_closed needs n >= 1, got {n}")
    p = np.asarray(polygon, np.float64).reshape(-1, 2)
    closed = np.vstack([p, p[:1]])
    seg = np.hypot(*np.diff(closed, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    if cum[-1] <= 0:
        return np.repeat(p[:1], n, axis=0).astype(np.float32)
    s = np.arange(n) * (cum[-1] / n)
    return np.stack([np.interp(s, cum, closed[:, 0]), np.interp(s, cum, closed[:, 1])], axis=1).astype(np.float32)


def first_crossing(polygon: np.ndarray) -> tuple[int, int] | None:
    """Indices ``(i, j)`` of two non-adjacent edges (edge k runs from vertex k to k+1) that
    intersect or touch, or None for a simple polygon."""
    p = np.asarray(polygon, np.float64).reshape(-1, 2)
    n = len(p)
    if n < 4:
        return None
    a, b = p, np.roll(p, -1, axis=0)
    eps = 1e-9 * max(1.0, float(np.abs(p).max())) ** 2

    def orient(o, q, r):  # twice the signed area of triangle o, q, r
        return (q[..., 0] - o[..., 0]) * (r[..., 1] - o[..., 1]) - (q[..., 1] - o[..., 1]) * (r[..., 0] - o[..., 0])

    def touches(o, q, r, d):  # r is collinear with o-q (d ~ 0) and within its bounding box
        lo, hi = np.minimum(o, q) - 1e-9, np.maximum(o, q) + 1e-9
        return (np.abs(d) <= eps) & np.all((lo <= r) & (r <= hi), axis=-1)

    for i in range(n - 2):
        j = np.arange(i + 2, n if i > 0 else n - 1)  # non-adjacent edges after i (edge n-1 neighbours edge 0)
        if len(j) == 0:
            continue
        ai, bi, aj, bj = a[i][None], b[i][None], a[j], b[j]
        d1, d2, d3, d4 = orient(aj, bj, ai), orient(aj, bj, bi), orient(ai, bi, aj), orient(ai, bi, bj)
        proper = (np.minimum(d1, d2) < -eps) & (np.maximum(d1, d2) > eps) \
            & (np.minimum(d3, d4) < -eps) & (np.maximum(d3, d4) > eps)
        touch = touches(aj, bj, ai, d1) | touches(aj, bj, bi, d2) | touches(ai, bi, aj, d3) | touches(ai, bi, bj, d4)
        hit = np.nonzero(proper | touch)[0]
        if len(hit):
            return i, int(j[hit[0]])
    return None


def simplify_contour(contour: np.ndarray, lo: int = _SIMPLIFY_RANGE[0], hi: int = _SIMPLIFY_RANGE[1]) -> np.ndarray:
    """Douglas-Peucker simplification of a closed contour to between ``lo`` and ``hi`` vertices
    (fewer when the contour itself has fewer), keeping it simple (non-self-crossing) if it was.

    Returns (M, 2) float32.
    """
    c = np.asarray(contour, np.float32).reshape(-1, 1, 2)
    if len(c) <= hi:
        return c.reshape(-1, 2).copy()
    # The vertex count falls as epsilon grows: bisect for the smallest epsilon giving <= hi.
    e_lo, e_hi = 0.0, max(1.0, 0.05 * cv2.arcLength(c, True))
    best = None
    for _ in range(24):
        mid = 0.5 * (e_lo + e_hi)
        approx = cv2.approxPolyDP(c, mid, True)
        if len(approx) <= hi:
            best, e_hi = approx, mid
        else:
            e_lo = mid
    if best is None or len(best) < min(lo, len(c)) or first_crossing(best.reshape(-1, 2)) is not None:
        best = resample_closed(c.reshape(-1, 2), hi)
    return best.reshape(-1, 2).astype(np.float32)


def largest_contour(mask: np.ndarray) -> np.ndarray | None:
    """External contour (K, 2) int32 of the largest connected region of a bool mask, or None."""
    m = np.ascontiguousarray(mask, np.uint8)
    if m.sum() >= 100:
        # A 3x3 opening drops one-pixel spurs whose contours would retrace themselves.
        opened = cv2.morphologyEx(m, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
        if opened.any():
            m = opened
    contours, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return None
    return max(contours, key=cv2.contourArea).reshape(-1, 2)


# ---------------------------------------------------------------------- validation
def _where(source: str | None) -> str:
    return f" in {source}" if source else ""


def _as_points(name: str, raw, source: str | None) -> np.ndarray:
    """Parse one raw outline into (N, 2) float64, checking every point is two finite numbers."""
    if isinstance(raw, np.ndarray):
        raw = raw.tolist()
    if not isinstance(raw, (list, tuple)):
        raise OutlineError(f"outline {name!r}{_where(source)} is {type(raw).__name__} {raw!r:.40}; "
                           f"give a list of [x, y] points, e.g. [[10, 20], [40, 20], [25, 50]]")
    pts = []
    for k, p in enumerate(raw):
        ok = isinstance(p, (list, tuple, np.ndarray)) and len(p) == 2 and all(
            isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))
            and math.isfinite(float(v)) for v in p)
        if not ok:
            raise OutlineError(f"outline {name!r}{_where(source)}: point {k} is {p!r:.60}; "
                               f"each point must be [x, y] with two finite numbers")
        pts.append((float(p[0]), float(p[1])))
    return np.array(pts, np.float64).reshape(-1, 2)


def validate_polygon(name: str, raw, *, image_size: tuple[int, int] | None = None,
                     source: str | None = None) -> np.ndarray:
    """Check one outline and return it as (N, 2) float32.

    Repeated consecutive points (and a closing copy of the first point) are dropped first.
    Raises :class:`OutlineError` naming ``name`` (and ``source``) when the outline has fewer than
    3 points, a non-numeric point, zero area, crossing edges, or a point outside the
    ``image_size = (width, height)`` frame (pixel centres 0..w-1, with half a pixel of slack).
    """
    pts = _as_points(name, raw, source)
    if len(pts):
        keep = np.r_[True, np.any(np.abs(np.diff(pts, axis=0)) > 1e-9, axis=1)]
        pts = pts[keep]
        if len(pts) > 1 and np.all(np.abs(pts[-1] - pts[0]) <= 1e-9):
            pts = pts[:-1]
    if len(pts) < 3:
        raise OutlineError(f"outline {name!r}{_where(source)} has {len(pts)} distinct point(s); an outline needs "
                           f"at least 3 [x, y] points going around the feature")
    if image_size is not None:
        w, h = image_size
        out = np.nonzero((pts[:, 0] < -0.5) | (pts[:, 0] > w - 0.5) | (pts[:, 1] < -0.5) | (pts[:, 1] > h - 0.5))[0]
        if len(out):
            x, y = pts[out[0]]
            raise OutlineError(f"outline {name!r}{_where(source)}: point {out[0]} ({x:g}, {y:g}) lies outside the "
                               f"{w}x{h} frame; keep every point within x 0..{w - 1}, y 0..{h - 1}")
    zero = f"outline {name!r}{_where(source)} encloses zero area (its points lie on a line or coincide); " \
           f"draw the points around the feature"
    spread = np.linalg.svd(pts - pts.mean(axis=0), compute_uv=False)
    if spread[1] <= 1e-6 * max(spread[0], 1.0):  # collinear: report that rather than overlapping edges
        raise OutlineError(zero)
    cross = first_crossing(pts)
    if cross is not None:
        i, j = cross
        n = len(pts)
        raise OutlineError(f"outline {name!r}{_where(source)} crosses itself: edge {i}-{(i + 1) % n} meets edge "
                           f"{j}-{(j + 1) % n} near ({pts[j, 0]:g}, {pts[j, 1]:g}); list the points in order "
                           f"around the feature so that no two edges cross")
    if abs(polygon_area(pts)) < 0.5:
        raise OutlineError(zero)
    return pts.astype(np.float32)


# ---------------------------------------------------------------------- loading
def _frame_index(value, source: str | None) -> int:
    if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < 0:
        raise OutlineError(f"outline frame{_where(source)} is {value!r}; give \"frame\" as a non-negative integer "
                           f"(the frame the outlines were drawn in)")
    return int(value)


def _from_mapping(data, *, names, frame, image_size, source) -> Outlines:
    if not isinstance(data, dict) or "features" not in data:
        raise OutlineError(f"outlines{_where(source)} must be an object {_JSON_SHAPE}")
    unknown = sorted(set(data) - {"frame", "features"})
    if unknown:
        raise OutlineError(f"outlines{_where(source)}: unknown key(s) {unknown}; expected {_JSON_SHAPE}")
    feats = data["features"]
    if not isinstance(feats, dict) or not feats:
        raise OutlineError(f"outlines{_where(source)}: \"features\" must be a non-empty object "
                           f"{{\"NAME\": [[x, y], ...]}}")
    f = _frame_index(data.get("frame", 0 if frame is None else frame), source)
    if frame is not None and "frame" in data and int(frame) != f:
        raise OutlineError(f"outlines{_where(source)} were drawn in frame {f} but frame {frame} was requested; "
                           f"drop one of the two or make them agree")
    order = list(feats)
    if names is not None:
        missing = [n for n in names if n not in feats]
        if missing:
            raise OutlineError(f"feature(s) {missing} have no outline{_where(source)} (it has {order}); "
                               f"add them or fix the names")
        order = list(names)
    out = {}
    for n in order:
        if not isinstance(n, str) or not n:
            raise OutlineError(f"outlines{_where(source)}: feature name {n!r} must be a non-empty string")
        out[n] = validate_polygon(n, feats[n], image_size=image_size, source=source)
    return _frozen(f, out)


def _from_mask(path: Path, *, names, frame, image_size) -> Outlines:
    src = str(path)
    labels = cv2.imread(src, cv2.IMREAD_UNCHANGED)
    if labels is None:
        raise OutlineError(f"cannot read the mask image {src}; give an 8- or 16-bit PNG of feature ids")
    if labels.ndim == 3:
        if not (labels == labels[..., :1]).all():
            raise OutlineError(f"mask {src} is a colour image; save it as a single-channel PNG with 0 = background "
                               f"and 1..N = feature ids")
        labels = labels[..., 0]
    if image_size is not None and (labels.shape[1], labels.shape[0]) != tuple(image_size):
        raise OutlineError(f"mask {src} is {labels.shape[1]}x{labels.shape[0]} but the frames are "
                           f"{image_size[0]}x{image_size[1]}; draw the mask at the video's size")
    present = [int(v) for v in np.unique(labels) if v != 0]
    if names is None:
        if not present:
            raise OutlineError(f"mask {src} is empty (all 0); paint each feature with its id 1..N")
        ids = {v: f"feature{v}" for v in present}
    else:
        if len(set(names)) != len(names):
            raise OutlineError(f"names for mask {src} repeat a name: {list(names)}; give each feature its own name")
        extra = [v for v in present if v > len(names)]
        if extra:
            raise OutlineError(f"mask {src} has id {extra[0]} but names lists only {len(names)} feature(s); "
                               f"give a name for every id 1..{max(present)}")
        ids = {k + 1: n for k, n in enumerate(names)}
    out = {}
    for v, name in ids.items():
        region = labels == v
        if not region.any():
            raise OutlineError(f"feature {name!r} (id {v}) has no pixels in mask {src}; paint it with value {v} "
                               f"or remove {name!r} from names")
        contour = largest_contour(region)
        if contour is None or len(contour) < 3 or cv2.contourArea(contour.astype(np.float32)) < 0.5:
            raise OutlineError(f"feature {name!r} (id {v}) in mask {src} has zero area (a line or a few pixels); "
                               f"paint the whole feature")
        out[name] = validate_polygon(name, simplify_contour(contour), image_size=(labels.shape[1], labels.shape[0]),
                                     source=src)
    return _frozen(_frame_index(frame if frame is not None else 0, src), out)


def _frozen(frame: int, feats: dict[str, np.ndarray]) -> Outlines:
    for a in feats.values():
        a.flags.writeable = False
    return Outlines(frame=frame, features=feats)


def load_outlines(spec, *, names: list[str] | None = None, frame: int | None = None,
                  image_size: tuple[int, int] | None = None) -> Outlines:
    """Load and validate the user's outlines.

    Parameters
    ----------
    spec : str | Path | dict | Outlines
        A path to a JSON file ``{"frame": F, "features": {"NAME": [[x, y], ...], ...}}``; a path
        to a label mask PNG (0 background, 1..N feature ids; each id's largest external contour,
        simplified to ~24-64 vertices); or an inline dict shaped like the JSON.
    names : feature names. For a mask, the names of ids 1..N in order (default ``"feature<id>"``);
        for JSON/inline outlines, the features to keep, in this order (each must be present).
    frame : the outline frame ``F`` for a mask (default 0); for JSON/inline, the default when the
        data gives no ``"frame"`` (a conflicting value is an error).
    image_size : (width, height) of the frames; when given, every point must lie inside.

    Returns
    -------
    Outlines
        (N, 2) float32 polygons in image pixels of frame ``F``.

    Raises
    ------
    OutlineError
        Naming the feature and the file, and saying how to fix it.
    """
    if isinstance(spec, Outlines):
        return _from_mapping({"frame": spec.frame, "features": dict(spec.features)}, names=names, frame=frame,
                             image_size=image_size, source=None)
    if isinstance(spec, dict):
        return _from_mapping(spec, names=names, frame=frame, image_size=image_size, source="inline outlines")
    if not isinstance(spec, (str, Path)):
        raise OutlineError(f"outlines must be a JSON/PNG path or a dict {_JSON_SHAPE}, got {type(spec).__name__}")
    path = Path(spec)
    if not path.is_file():
        raise OutlineError(f"outline file {str(path)!r} not found; give a JSON file {_JSON_SHAPE} or a mask PNG")
    if path.suffix.lower() in _MASK_SUFFIXES:
        return _from_mask(path, names=names, frame=frame, image_size=image_size)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as e:
        raise OutlineError(f"{path} is not valid JSON (line {e.lineno} column {e.colno}: {e.msg}); "
                           f"expected {_JSON_SHAPE}") from None
    except UnicodeDecodeError:
        raise OutlineError(f"{path} is not a UTF-8 JSON text file; give a JSON file {_JSON_SHAPE} "
                           f"or a mask with a .png suffix") from None
    return _from_mapping(data, names=names, frame=frame, image_size=image_size, source=str(path))


# ---------------------------------------------------------------------- shrink-wrap
_MAX_SHIFT = 0.05   # largest centroid move of a shrink-wrap, in equivalent diameters


def _centroid(mask: np.ndarray) -> np.ndarray:
    ys, xs = np.nonzero(mask)
    return np.array([xs.mean(), ys.mean()])


def shrink_wrap(image: np.ndarray, polygon: np.ndarray, *, iterations: int = 4) -> np.ndarray:
    """Shrink-wrap a user polygon onto the feature's edge contour (the paper's ref. [14]).

    GrabCut is seeded by the polygon: pixels beyond a small margin outside it are background,
    the margin band probable background, the inside probable foreground, and an eroded core
    (the deeper half of the polygon's interior) foreground. The largest foreground component's
    external contour, simplified, is the result.

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB, the frame the polygon was drawn in.
    polygon : (N, 2) float image pixels, a closed simple polygon drawn around the feature.
    iterations : GrabCut iterations.

    Returns
    -------
    (M, 2) float32 image pixels; the input polygon (as float32) when the result is degenerate
    (area under 20 % of the polygon's, more than 10 % of it outside the polygon, crossing
    itself, or its centroid more than 5 % of the polygon's equivalent diameter from the polygon's:
    a rough outline is drawn centred on its feature, and a wrap that moves the centre that far
    has cut a part of the feature off, e.g. limbs whose colour GrabCut gave to the background).
    """
    poly = np.asarray(polygon, np.float32).reshape(-1, 2)
    h, w = image.shape[:2]
    area = abs(polygon_area(poly))
    if area < 30:  # too small for colour models
        return poly.copy()
    margin = int(np.clip(round(0.04 * math.sqrt(area)), 2, 6))
    pad = margin + max(8, int(0.25 * math.sqrt(area)))
    x0, y0 = np.floor(poly.min(axis=0)).astype(int) - pad
    x1, y1 = np.ceil(poly.max(axis=0)).astype(int) + pad + 1
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, w), min(y1, h)
    if x1 - x0 < 4 or y1 - y0 < 4:
        return poly.copy()
    crop = np.ascontiguousarray(image[y0:y1, x0:x1, :3])
    local = poly - np.array([x0, y0], np.float32)
    inside = polygon_mask(local, (x1 - x0, y1 - y0))
    if inside.sum() < 30:
        return poly.copy()
    band = cv2.dilate(inside.astype(np.uint8), cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * margin + 1,) * 2))
    dist = cv2.distanceTransform(np.pad(inside, 1).astype(np.uint8), cv2.DIST_L2, 5)[1:-1, 1:-1]
    seed = np.full(inside.shape, cv2.GC_BGD, np.uint8)
    seed[band > 0] = cv2.GC_PR_BGD
    seed[inside] = cv2.GC_PR_FGD
    seed[dist > 0.5 * dist.max()] = cv2.GC_FGD
    bgd, fgd = np.zeros((1, 65), np.float64), np.zeros((1, 65), np.float64)
    # GrabCut's k-means starts from OpenCV's global RNG: seed it, or the outline (and the whole
    # track) would depend on whatever ran before in the process.
    cv2.setRNGSeed(0)
    try:
        cv2.grabCut(crop, seed, None, bgd, fgd, int(iterations), cv2.GC_INIT_WITH_MASK)
    except cv2.error:  # e.g. one class has too few distinct colours for its mixture model
        return poly.copy()
    fg = (seed == cv2.GC_FGD) | (seed == cv2.GC_PR_FGD)
    contour = largest_contour(fg)
    if contour is None or len(contour) < 3:
        return poly.copy()
    result = simplify_contour(contour)
    got = polygon_mask(result, (x1 - x0, y1 - y0))
    n = int(got.sum())
    if n < 0.2 * inside.sum() or (got & ~inside).sum() > 0.1 * n or first_crossing(result) is not None:
        return poly.copy()
    shift = np.hypot(*(_centroid(got) - _centroid(inside)))
    if shift > _MAX_SHIFT * 2.0 * math.sqrt(inside.sum() / math.pi):
        return poly.copy()
    return (result + np.array([x0, y0], np.float32)).astype(np.float32)
