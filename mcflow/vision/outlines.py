"""User outlines: loading, validation and shrink-wrapping (paper Sec. 3.1, ref. [14]).

The user outlines each feature once, in one frame ``F``: as a JSON file
``{"frame": F, "features": {"NAME": [[x, y], ...], ...}}``, as the same structure inline, or as a
label mask PNG (0 background, 1..N feature ids). Every polygon is validated (clear errors naming
the feature) and may then be shrink-wrapped onto the feature's edge with GrabCut. Files are read
by :mod:`.outline_files`, which never trusts their bytes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from ..log import warn
from .outline_files import JSON_SHAPE as _JSON_SHAPE
from .outline_files import OutlineError, read_json, read_label_image, show_path

__all__ = ["OutlineError", "Outlines", "load_outlines", "validate_polygon", "polygon_area", "polygon_mask",
           "resample_closed", "first_crossing", "simplify_contour", "largest_contour", "shrink_wrap"]

_JSON_SUFFIXES = (".json",)
_MASK_SUFFIXES = (".png", ".tif", ".tiff", ".bmp")
_LOSSY_SUFFIXES = (".jpg", ".jpeg", ".webp")
_SIMPLIFY_RANGE = (24, 64)
# Limits that keep validation (and tracking) quick whatever the input: the paper's clips have a
# handful of features, and a few hundred points follow any outline.
_MAX_FEATURES = 256
_MAX_POINTS = 5000  # the crossing check is near-linear for real outlines, quadratic at worst
# float32 (the outlines' dtype) holds whole pixels exactly only up to 2^24, and the area and
# crossing arithmetic overflows long before 1e300.
_MAX_COORD = float(2 ** 24)


@dataclass(frozen=True)
class Outlines:
    """Validated outlines of every feature in one frame.

    Attributes
    ----------
    frame : int
        The frame ``F`` the outlines were drawn in.
    features : dict[str, (N, 2) float32]
        Closed polygon per feature name (N >= 3, simple, non-zero area), image pixels of ``frame``
        (as drawn: it may stick out of the frame, see :func:`validate_polygon`), in the order given
        by the user.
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
    """Indices ``(i, j)``, ``i < j``, of two non-adjacent edges (edge k runs from vertex k to k+1)
    that intersect or touch, the smallest such pair in ``(i, j)`` order; None for a simple polygon.

    Only edges whose bounding boxes overlap are compared (sort and sweep along x), so an outline
    of thousands of points is checked in well under a second.
    """
    p = np.asarray(polygon, np.float64).reshape(-1, 2)
    n = len(p)
    if n < 4:
        return None
    a, b = p, np.roll(p, -1, axis=0)
    eps = 1e-9 * max(1.0, float(np.abs(p).max())) ** 2
    lo, hi = np.minimum(a, b) - 2e-9, np.maximum(a, b) + 2e-9  # the touch test's slack, and some
    order = np.argsort(lo[:, 0], kind="stable")
    # Sorted by left end, edge order[k] can only meet order[k+1 .. ends[k]-1]: those starting before it ends.
    ends = np.searchsorted(lo[order, 0], hi[order, 0], side="right")
    counts = np.maximum(ends - np.arange(n) - 1, 0)
    best = None
    k0 = 0
    while k0 < n:  # in slices of about a million candidate pairs, to bound memory
        k1 = k0 + max(1, int(np.searchsorted(np.cumsum(counts[k0:]), 1 << 20, side="right")))
        ks = np.repeat(np.arange(k0, k1), counts[k0:k1])
        first = np.cumsum(counts[k0:k1]) - counts[k0:k1]
        ms = ks + 1 + np.arange(len(ks)) - np.repeat(first, counts[k0:k1])
        i, j = np.minimum(order[ks], order[ms]), np.maximum(order[ks], order[ms])
        keep = (j - i >= 2) & ~((i == 0) & (j == n - 1)) & (lo[i, 1] <= hi[j, 1]) & (lo[j, 1] <= hi[i, 1])
        i, j = i[keep], j[keep]
        hit = _edges_meet(a[i], b[i], a[j], b[j], eps)
        if hit.any():
            ij = min(zip(i[hit].tolist(), j[hit].tolist()))
            best = ij if best is None else min(best, ij)
        k0 = k1
    return best


def _edges_meet(ai, bi, aj, bj, eps: float) -> np.ndarray:
    """Per pair of segments ai-bi, aj-bj (each (P, 2)): whether they cross or touch."""
    def orient(o, q, r):  # twice the signed area of triangle o, q, r
        return (q[..., 0] - o[..., 0]) * (r[..., 1] - o[..., 1]) - (q[..., 1] - o[..., 1]) * (r[..., 0] - o[..., 0])

    def touches(o, q, r, d):  # r is collinear with o-q (d ~ 0) and within its bounding box
        lo, hi = np.minimum(o, q) - 1e-9, np.maximum(o, q) + 1e-9
        return (np.abs(d) <= eps) & np.all((lo <= r) & (r <= hi), axis=-1)

    d1, d2, d3, d4 = orient(aj, bj, ai), orient(aj, bj, bi), orient(ai, bi, aj), orient(ai, bi, bj)
    proper = (np.minimum(d1, d2) < -eps) & (np.maximum(d1, d2) > eps) \
        & (np.minimum(d3, d4) < -eps) & (np.maximum(d3, d4) > eps)
    return proper | touches(aj, bj, ai, d1) | touches(aj, bj, bi, d2) | touches(ai, bi, aj, d3) \
        | touches(ai, bi, bj, d4)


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


def _nm(name) -> str:
    """A feature name for a one-line message: repr'd (a newline stays escaped), cut at 40 characters."""
    r = repr(name)
    return r if len(r) <= 40 else r[:36] + "..." + r[-1]


def _finite_number(v) -> bool:
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
        return False
    try:
        return math.isfinite(float(v))
    except OverflowError:  # an integer beyond any float (JSON allows any number of digits)
        return False


def _as_points(name: str, raw, source: str | None) -> np.ndarray:
    """Parse one raw outline into (N, 2) float64, checking every point is two finite numbers."""
    if isinstance(raw, np.ndarray):
        raw = raw.tolist()
    if not isinstance(raw, (list, tuple)):
        raise OutlineError(f"outline {_nm(name)}{_where(source)} is {type(raw).__name__} {raw!r:.40}; "
                           f"give a list of [x, y] points, e.g. [[10, 20], [40, 20], [25, 50]]")
    if len(raw) > _MAX_POINTS:
        raise OutlineError(f"outline {_nm(name)}{_where(source)} has {len(raw)} points, over the {_MAX_POINTS} "
                           f"accepted; simplify it (a few hundred points follow any shape)")
    pts = []
    for k, p in enumerate(raw):
        pair = isinstance(p, (list, tuple)) or (isinstance(p, np.ndarray) and p.ndim == 1)
        if not (pair and len(p) == 2 and all(_finite_number(v) for v in p)):
            raise OutlineError(f"outline {_nm(name)}{_where(source)}: point {k} is {p!r:.60}; "
                               f"each point must be [x, y] with two finite numbers")
        pts.append((float(p[0]), float(p[1])))
    return np.array(pts, np.float64).reshape(-1, 2)


def _covers_a_pixel(pts: np.ndarray, w: int, h: int) -> bool:
    """Whether ``polygon_mask`` (which the tracker starts from) is non-empty on a w x h frame."""
    x0, y0 = np.maximum(np.floor(pts.min(axis=0)).astype(int), 0)
    x1, y1 = np.minimum(np.ceil(pts.max(axis=0)).astype(int) + 1, (w, h))
    return x1 > x0 and y1 > y0 and bool(polygon_mask(pts - (x0, y0), (x1 - x0, y1 - y0)).any())


def validate_polygon(name: str, raw, *, image_size: tuple[int, int] | None = None,
                     source: str | None = None) -> np.ndarray:
    """Check one outline and return it as (N, 2) float32.

    Repeated consecutive points (and a closing copy of the first point) are dropped first.
    Raises :class:`OutlineError` naming ``name`` (and ``source``) when the outline has fewer than
    3 points (or over 5000), a non-numeric point, zero area or crossing edges.

    With ``image_size = (width, height)``, the outline may stick out of the frame, by up to half
    the frame's width or height (a feature entering or leaving the view: it is kept as drawn, and
    the tracker starts from the part inside); it must cover at least one pixel of the frame, and a
    point farther out is refused as a sign of an outline drawn at another resolution.
    """
    pts = _as_points(name, raw, source)
    nm, where = _nm(name), _where(source)
    if image_size is not None:
        w, h = int(image_size[0]), int(image_size[1])
        x, y = pts[:, 0], pts[:, 1]
        far = np.nonzero((x < -w / 2) | (x > w - 1 + w / 2) | (y < -h / 2) | (y > h - 1 + h / 2))[0]
        if len(far):
            x, y = pts[far[0]]
            raise OutlineError(f"outline {nm}{where}: point {far[0]} ({x:g}, {y:g}) is far outside the {w}x{h} "
                               f"frame; give points in the frame's pixels (x 0..{w - 1}, y 0..{h - 1}, at most "
                               f"half a frame beyond an edge)")
    big = np.nonzero(np.abs(pts).max(axis=1, initial=0.0) > _MAX_COORD)[0]
    if len(big):
        x, y = pts[big[0]]
        raise OutlineError(f"outline {nm}{where}: point {big[0]} ({x:g}, {y:g}) is beyond {_MAX_COORD:.0f} px; "
                           f"give the points in image pixels")
    if len(pts):
        keep = np.r_[True, np.any(np.abs(np.diff(pts, axis=0)) > 1e-9, axis=1)]
        pts = pts[keep]
        if len(pts) > 1 and np.all(np.abs(pts[-1] - pts[0]) <= 1e-9):
            pts = pts[:-1]
    if len(pts) < 3:
        raise OutlineError(f"outline {nm}{where} has {len(pts)} distinct point(s); an outline needs "
                           f"at least 3 [x, y] points going around the feature")
    zero = f"outline {nm}{where} encloses zero area (its points lie on a line or coincide); " \
           f"draw the points around the feature"
    spread = np.linalg.svd(pts - pts.mean(axis=0), compute_uv=False)
    if spread[1] <= 1e-6 * max(spread[0], 1.0):  # collinear: report that rather than overlapping edges
        raise OutlineError(zero)
    cross = first_crossing(pts)
    if cross is not None:
        i, j = cross
        n = len(pts)
        raise OutlineError(f"outline {nm}{where} crosses itself: edge {i}-{(i + 1) % n} meets edge "
                           f"{j}-{(j + 1) % n} near ({pts[j, 0]:g}, {pts[j, 1]:g}); list the points in order "
                           f"around the feature so that no two edges cross")
    if abs(polygon_area(pts)) < 0.5:
        raise OutlineError(zero)
    if image_size is not None and not _covers_a_pixel(pts, w, h):
        raise OutlineError(f"outline {nm}{where} covers no pixel of the {w}x{h} frame; draw it around the "
                           f"feature, in the frame's pixels (x 0..{w - 1}, y 0..{h - 1})")
    return pts.astype(np.float32)


# ---------------------------------------------------------------------- loading
def _json_kind(value) -> str:
    for types, kind in (((bool,), "true/false"), ((int, float), "a number"), ((str,), "a string"),
                        ((list, tuple), "a list"), ((type(None),), "null")):
        if isinstance(value, types):
            return kind
    return type(value).__name__


def _frame_index(value, source: str | None) -> int:
    if not isinstance(value, (int, np.integer)) or isinstance(value, (bool, np.bool_)) or value < 0:
        raise OutlineError(f"outline frame{_where(source)} is {value!r:.40}; give \"frame\" as a non-negative "
                           f"integer (the frame the outlines were drawn in)")
    return int(value)


def _check_names(names, source: str | None) -> list[str] | None:
    if names is None:
        return None
    for_ = f" for {source}" if source else ""
    if not isinstance(names, (list, tuple)):
        raise OutlineError(f"names{for_} must be a list of feature names, e.g. [ball, bat]; got {names!r:.40}")
    for n in names:
        if not isinstance(n, str) or not n:
            raise OutlineError(f"names{for_}: feature name {_nm(n)} must be a non-empty string")
    dup = next((n for k, n in enumerate(names) if n in names[:k]), None)
    if dup is not None:
        raise OutlineError(f"names{for_} repeat a name: {_nm(dup)}; give each feature its own name")
    if len(names) > _MAX_FEATURES:
        raise OutlineError(f"names{for_} list {len(names)} features, over the {_MAX_FEATURES} mcflow tracks")
    return list(names)


def _check_clip(f: int, clip_frames: int | None, what: str, fix: str) -> None:
    if clip_frames is not None and f >= clip_frames:
        raise OutlineError(f"{what} drawn in frame {f}, but the clip has frames 0..{clip_frames - 1}; {fix}")


def _from_mapping(data, *, names, frame, image_size, clip_frames, source) -> Outlines:
    where = _where(source)
    if not isinstance(data, dict):
        raise OutlineError(f"outlines{where} must be an object {_JSON_SHAPE}, not {_json_kind(data)}")
    if "features" not in data:
        raise OutlineError(f"outlines{where} must be an object {_JSON_SHAPE} (\"features\" is missing)")
    unknown = [k for k in data if k not in ("frame", "features")]
    if unknown:
        raise OutlineError(f"outlines{where}: unknown key(s) {unknown!r:.60}; expected {_JSON_SHAPE}")
    feats = data["features"]
    if not isinstance(feats, dict) or not feats:
        raise OutlineError(f"outlines{where}: \"features\" must be a non-empty object "
                           f"{{\"NAME\": [[x, y], ...]}}")
    if len(feats) > _MAX_FEATURES:
        raise OutlineError(f"outlines{where} have {len(feats)} features, over the {_MAX_FEATURES} mcflow tracks; "
                           f"outline only the moving objects")
    if "frame" in data:
        f = _frame_index(data["frame"], source)
    elif frame is not None:
        f = _frame_index(frame, source)
    else:
        # Usable as frame 0, as documented; but outlines drawn on another frame would then be
        # tracked from the wrong place, so say so.
        f = 0
        warn(f"{source or 'the outlines'}: no \"frame\" given, so frame 0 is assumed; add \"frame\": F, the frame "
             f"the outlines were drawn in")
    if frame is not None and "frame" in data and frame != f:
        raise OutlineError(f"outlines{where} were drawn in frame {f} but frame {frame!r:.20} was requested; "
                           f"drop one of the two or make them agree")
    _check_clip(f, clip_frames, f"outlines{where} are", "set \"frame\" to the frame they were drawn in")
    order = list(feats)
    if names is not None:
        missing = [n for n in names if n not in feats]
        if missing:
            raise OutlineError(f"feature(s) {missing!r:.60} have no outline{where} (it has {order!r:.60}); "
                               f"add them or fix the names")
        order = names
    out = {}
    for n in order:
        if not isinstance(n, str) or not n.strip():
            raise OutlineError(f"outlines{where}: feature name {_nm(n)} must be a non-empty string")
        out[n] = validate_polygon(n, feats[n], image_size=image_size, source=source)
    return _frozen(f, out)


def _from_mask(path: Path, *, names, frame, image_size, clip_frames) -> Outlines:
    src = show_path(path)
    labels = read_label_image(path, image_size)
    present = np.unique(labels)
    present = [int(v) for v in present[present != 0]]
    if not present:
        raise OutlineError(f"mask {src} is empty (all 0); paint each feature with its id 1..N")
    if len(present) > _MAX_FEATURES:
        raise OutlineError(f"mask {src} holds {len(present)} different ids, over the {_MAX_FEATURES} features "
                           f"mcflow tracks; a mask is 0 = background and 1..N = feature ids")
    if names is None:
        ids = {v: f"feature{v}" for v in present}
    else:
        extra = [v for v in present if v > len(names)]
        if extra:
            scaled = " (they look scaled by 257: save the mask as 8-bit)" \
                if labels.dtype == np.uint16 and all(v % 257 == 0 for v in present) else ""
            raise OutlineError(f"mask {src} has id {extra[0]} but names lists only {len(names)} feature(s){scaled}; "
                               f"give a name for every id 1..{max(present)}")
        ids = {k + 1: n for k, n in enumerate(names)}
    f = _frame_index(frame if frame is not None else 0, src)
    _check_clip(f, clip_frames, f"mask {src} is (by the `frame` param)", "set `frame` to the frame the mask was "
                "drawn in")
    out = {}
    for v, name in ids.items():
        region = labels == v
        if not region.any():
            raise OutlineError(f"feature {_nm(name)} (id {v}) has no pixels in mask {src}; paint it with value {v} "
                               f"or remove {_nm(name)} from names")
        contour = largest_contour(region)
        if contour is None or len(contour) < 3 or cv2.contourArea(contour.astype(np.float32)) < 0.5:
            raise OutlineError(f"feature {_nm(name)} (id {v}) in mask {src} has zero area (a line or a few "
                               f"pixels); paint the whole feature")
        out[name] = validate_polygon(name, simplify_contour(contour), image_size=(labels.shape[1], labels.shape[0]),
                                     source=src)
    return _frozen(f, out)


def _frozen(frame: int, feats: dict[str, np.ndarray]) -> Outlines:
    for a in feats.values():
        a.flags.writeable = False
    return Outlines(frame=frame, features=feats)


def load_outlines(spec, *, names: list[str] | None = None, frame: int | None = None,
                  image_size: tuple[int, int] | None = None, clip_frames: int | None = None) -> Outlines:
    """Load and validate the user's outlines.

    Parameters
    ----------
    spec : str | Path | dict | Outlines
        A path to a ``.json`` file ``{"frame": F, "features": {"NAME": [[x, y], ...], ...}}``
        (UTF-8, -16 or -32 as JSON allows, a byte-order mark is fine; at most 16 MB); a path to
        a label mask ``.png``/``.tif``/``.bmp`` (0 background, 1..N feature ids, 8- or 16-bit;
        each id's largest external contour, simplified to ~24-64 vertices); or an inline dict
        shaped like the JSON. Other suffixes are refused (a JPEG's compression blurs the ids).
    names : feature names. For a mask, the names of ids 1..N in order (default ``"feature<id>"``);
        for JSON/inline outlines, the features to keep, in this order (each must be present).
    frame : the outline frame ``F`` for a mask (default 0); for JSON/inline, the default when the
        data gives no ``"frame"`` (a conflicting value is an error). With neither, JSON/inline
        outlines are taken as drawn in frame 0, with a warning.
    image_size : (width, height) of the frames; when given, every outline must cover a pixel of
        the frame and stay within half a frame of it (see :func:`validate_polygon`), and a mask
        must have this size.
    clip_frames : the number of frames in the clip; when given, ``F`` must be one of them.

    Returns
    -------
    Outlines
        (N, 2) float32 polygons in image pixels of frame ``F``, at most 256 features.

    Raises
    ------
    OutlineError
        Naming the feature and the file, and saying how to fix it, for any input at all.
    """
    if isinstance(spec, Outlines):
        return _from_mapping({"frame": spec.frame, "features": dict(spec.features)},
                             names=_check_names(names, None), frame=frame, image_size=image_size,
                             clip_frames=clip_frames, source=None)
    if isinstance(spec, dict):
        return _from_mapping(spec, names=_check_names(names, "inline outlines"), frame=frame, image_size=image_size,
                             clip_frames=clip_frames, source="inline outlines")
    if not isinstance(spec, (str, Path)):
        raise OutlineError(f"outlines must be a JSON/PNG path or a dict {_JSON_SHAPE}, got {type(spec).__name__}")
    path = Path(spec)
    src = show_path(path)
    try:
        kind = "folder" if path.is_dir() else "file" if path.is_file() else "other" if path.exists() else None
    except (OSError, ValueError):  # a name the system cannot even look up: too long, a NUL byte
        raise OutlineError(f"outline file name {src!r:.80} is not a usable path; give a JSON file or a mask PNG") \
            from None
    if kind is None:
        raise OutlineError(f"outline file {str(path)!r:.200} not found; give a JSON file {_JSON_SHAPE} or a mask PNG")
    if kind == "folder":
        raise OutlineError(f"outline path {src} is a folder; give a JSON file {_JSON_SHAPE} or a mask PNG")
    if kind == "other":
        raise OutlineError(f"outline path {src} is not a regular file (a pipe or a device?); give a JSON file "
                           f"or a mask PNG")
    suffix = path.suffix.lower()
    if suffix in _MASK_SUFFIXES:
        return _from_mask(path, names=_check_names(names, f"mask {src}"), frame=frame, image_size=image_size,
                          clip_frames=clip_frames)
    if suffix in _LOSSY_SUFFIXES:
        raise OutlineError(f"mask {src} is a {suffix[1:].upper()}, whose compression blurs the feature ids; "
                           f"save the mask as PNG")
    if suffix not in _JSON_SUFFIXES:
        has = f"has the suffix {suffix!r}" if suffix else "has no suffix"
        raise OutlineError(f"outline file {src} {has}; give a .json outline file or a {'/'.join(_MASK_SUFFIXES)} "
                           f"mask")
    data = read_json(path)
    return _from_mapping(data, names=_check_names(names, src), frame=frame, image_size=image_size,
                         clip_frames=clip_frames, source=src)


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
