"""User outlines: loading and validation (paper Sec. 3.1); shrink-wrapping is in :mod:`.polygons`.

The user outlines each feature once, in one frame ``F``: as a JSON file
``{"frame": F, "features": {"NAME": [[x, y], ...], ...}}``, as the same structure inline, or as a
label mask PNG (0 background, 1..N feature ids). Every polygon is validated (clear errors naming
the feature) and may then be shrink-wrapped onto the feature's edge with GrabCut. Files are read
by :mod:`.outline_files`, which never trusts their bytes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from ..log import warn
from .outline_files import JSON_SHAPE as _JSON_SHAPE
from .outline_files import OutlineError, read_json, read_label_image, show_path
from .parts import check_parents, split_part
from .polygons import first_crossing, largest_contour, polygon_area, polygon_mask, simplify_contour

__all__ = ["OutlineError", "Outlines", "load_outlines", "validate_polygon"]

_JSON_SUFFIXES = (".json",)
_MASK_SUFFIXES = (".png", ".tif", ".tiff", ".bmp")
_LOSSY_SUFFIXES = (".jpg", ".jpeg", ".webp")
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
    parents : dict[str, str]
        ``{part: parent}`` for the features outlined as parts of another (:mod:`.parts`).
    """

    frame: int
    features: dict[str, np.ndarray]
    parents: dict[str, str] = field(default_factory=dict)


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


def _from_mapping(data, *, names, frame, image_size, clip_frames, source, parents=None) -> Outlines:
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
    out, links = {}, {}
    for n in order:
        if not isinstance(n, str) or not n.strip():
            raise OutlineError(f"outlines{where}: feature name {_nm(n)} must be a non-empty string")
        raw, parent = split_part(n, feats[n], where)
        out[n] = validate_polygon(n, raw, image_size=image_size, source=source)
        if parent is not None:
            links[n] = parent
    return _frozen(f, out, _merged(links, parents, where))


def _merged(links: dict, parents, where: str) -> dict:
    """The file's ``parent`` links and the ``parents`` param together (they must agree)."""
    if parents is None:
        return links
    if not isinstance(parents, dict) or not all(isinstance(k, str) and isinstance(v, str)
                                                for k, v in parents.items()):
        raise OutlineError(f"parents must map part names to parent names, e.g. {{racket: body}}; got {parents!r:.60}")
    for k, v in parents.items():
        if links.get(k, v) != v:
            raise OutlineError(f"feature {_nm(k)}{where} has parent {_nm(links[k])} but parents gives {_nm(v)}; "
                               f"drop one of the two or make them agree")
    return {**links, **parents}


def _from_mask(path: Path, *, names, frame, image_size, clip_frames, parents=None) -> Outlines:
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
    return _frozen(f, out, _merged({}, parents, f" in {src}"))


def _frozen(frame: int, feats: dict[str, np.ndarray], parents: dict) -> Outlines:
    for a in feats.values():
        a.flags.writeable = False
    return Outlines(frame=frame, features=feats, parents=check_parents(parents, feats))


def load_outlines(spec, *, names: list[str] | None = None, frame: int | None = None,
                  image_size: tuple[int, int] | None = None, clip_frames: int | None = None,
                  parents: dict[str, str] | None = None) -> Outlines:
    """Load and validate the user's outlines.

    Parameters
    ----------
    spec : str | Path | dict | Outlines
        A path to a ``.json`` file ``{"frame": F, "features": {"NAME": [[x, y], ...], ...}}``
        (UTF-8, -16 or -32 as JSON allows, a byte-order mark is fine; at most 16 MB); a path to
        a label mask ``.png``/``.tif``/``.bmp`` (0 background, 1..N feature ids, 8- or 16-bit;
        each id's largest external contour, simplified to ~24-64 vertices); or an inline dict
        shaped like the JSON. Other suffixes are refused (a JPEG's compression blurs the ids).
        A JSON feature may be ``{"outline": [[x, y], ...], "parent": "NAME"}``: a part of another
        feature (:mod:`.parts`).
    names : feature names. For a mask, the names of ids 1..N in order (default ``"feature<id>"``);
        for JSON/inline outlines, the features to keep, in this order (each must be present).
    frame : the outline frame ``F`` for a mask (default 0); for JSON/inline, the default when the
        data gives no ``"frame"`` (a conflicting value is an error). With neither, JSON/inline
        outlines are taken as drawn in frame 0, with a warning.
    image_size : (width, height) of the frames; when given, every outline must cover a pixel of
        the frame and stay within half a frame of it (see :func:`validate_polygon`), and a mask
        must have this size.
    clip_frames : the number of frames in the clip; when given, ``F`` must be one of them.
    parents : ``{part: parent}`` links beside (and agreeing with) the file's own; the way to give
        them for a mask.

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
                             clip_frames=clip_frames, source=None, parents={**spec.parents, **(parents or {})})
    if isinstance(spec, dict):
        return _from_mapping(spec, names=_check_names(names, "inline outlines"), frame=frame, image_size=image_size,
                             clip_frames=clip_frames, source="inline outlines", parents=parents)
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
                          clip_frames=clip_frames, parents=parents)
    if suffix in _LOSSY_SUFFIXES:
        raise OutlineError(f"mask {src} is a {suffix[1:].upper()}, whose compression blurs the feature ids; "
                           f"save the mask as PNG")
    if suffix not in _JSON_SUFFIXES:
        has = f"has the suffix {suffix!r}" if suffix else "has no suffix"
        raise OutlineError(f"outline file {src} {has}; give a .json outline file or a {'/'.join(_MASK_SUFFIXES)} "
                           f"mask")
    data = read_json(path)
    return _from_mapping(data, names=_check_names(names, src), frame=frame, image_size=image_size,
                         clip_frames=clip_frames, source=src, parents=parents)
