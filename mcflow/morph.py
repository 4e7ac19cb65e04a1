"""Morphs: a style that moves from one preset to another over a frame range (paper Sec. 5).

A graph's ``style:`` may be a *morph*::

    style: {from: streaks, to: echoes, frames: [0, 120], ease: smooth}

or a list of such segments (a later segment's ``from`` defaults to the ``to`` before it)::

    style:
      - {from: streaks, to: echoes, frames: [0, 60]}
      - {to: blur, frames: [90, 150], ease: smooth}

``from`` and ``to`` name presets (or style files, or are inline style mappings with ``base:``).
Before the first segment the first ``from`` applies; inside segment ``[a, b]`` every param moves
from its ``from`` value to its ``to`` value by the ease (``linear`` or ``smooth``) of
``u = (t - a) / (b - a)``; between segments and after the last the previous ``to`` applies; where
one segment ends on the frame the next begins, the later one holds that frame. Numbers and
colours (per component) interpolate; integer params are rounded to the nearest whole number;
booleans and names switch at the segment's midpoint (the first frame with ``u >= 1/2``). A preset's
own keyframes keep playing inside the morph: the mix is taken of the two values at each frame.

The morph is compiled into ordinary keyframe lists (:func:`compile_morph`), so everything downstream
(per-frame keys, ``explain``'s dirty frames, ``--set`` overrides) works on it as on hand-written
keyframes: a segment between plain values is two keyframes for a number, a hold keyframe per
whole-number step for an integer, one hold keyframe for a boolean or name; a param that a preset
keyframes itself is sampled at every frame of the morph's span (at most
:data:`~mcflow.keyframes.MAX_KEYFRAMES` frames).

Pure (stdlib only).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from .keyframes import (FRAME_LIMIT, MAX_KEYFRAMES, StyleError, is_keyframes, is_number, is_whole, sections,
                        show, suggest, value_at)

MORPH_KEYS = ("from", "to", "frames", "ease")
MORPH_EASES = ("linear", "smooth")
MAX_SEGMENTS = 100


class MorphError(StyleError):
    """A malformed morph; ``where`` is the key path inside ``style:`` (``(1, "frames")``)."""

    def __init__(self, message: str, where: tuple = ()):
        super().__init__(message)
        self.where = where

    def __reduce__(self):
        return (type(self), (self.message, self.where), self.__dict__)


def is_morph(raw) -> bool:
    """Whether a graph's ``style:`` value is a morph (a mapping with ``from``/``to``, or a list)."""
    if isinstance(raw, dict):
        return "from" in raw or "to" in raw
    return isinstance(raw, list)


def segments_of(raw) -> tuple[list[dict], dict]:
    """Check a morph's shape; return its segments (``from`` filled in) and the mapping form's
    extra style sections (overrides applied over the morph)."""
    overrides = {}
    if isinstance(raw, dict):
        items = [{k: v for k, v in raw.items() if k in MORPH_KEYS}]
        overrides = {k: v for k, v in raw.items() if k not in MORPH_KEYS}
        if "base" in overrides:
            raise MorphError("a morph has no base:; put base: inside its from/to styles", ("base",))
        for k, v in overrides.items():
            if not isinstance(v, dict):
                raise MorphError(f"morph: unknown key {show(k)}{suggest(k, MORPH_KEYS)}; a morph has from, "
                                 "to, frames and ease, and style sections beside them", (k,))
        wheres = [()]
    else:
        if not raw:
            raise MorphError("a morph list needs at least one segment like {from: streaks, to: blur, "
                             "frames: [0, 60]}")
        if len(raw) > MAX_SEGMENTS:
            raise MorphError(f"{len(raw)} morph segments; a style takes at most {MAX_SEGMENTS}")
        items, wheres = raw, [(i,) for i in range(len(raw))]
    segs: list[dict] = []
    for i, (item, where) in enumerate(zip(items, wheres)):
        at = f"morph segment {i + 1}: " if len(items) > 1 or not isinstance(raw, dict) else "morph: "
        if not isinstance(item, dict):
            raise MorphError(f"{at}expected a mapping like {{from: streaks, to: blur, frames: [0, 60]}}, "
                             f"got {show(item)}", where)
        for k in item:
            if k not in MORPH_KEYS:
                raise MorphError(f"{at}unknown key {show(k)}{suggest(k, MORPH_KEYS)}; a segment has "
                                 "from, to, frames and ease", where + (k,))
        if "from" not in item and not segs:
            raise MorphError(f"{at}needs from: (the style it starts from)", where)
        for k in ("to", "frames"):
            if k not in item:
                raise MorphError(f"{at}needs {k}:", where)
        for k in ("from", "to"):
            v = item.get(k, "")
            if k in item and not (isinstance(v, str) and v) and not isinstance(v, dict):
                raise MorphError(f"{at}{k}: must name a preset or a style file, or be a style mapping, "
                                 f"got {show(v)}", where + (k,))
        frames = item["frames"]
        if not (isinstance(frames, list) and len(frames) == 2 and all(is_whole(f) for f in frames)):
            raise MorphError(f"{at}frames: must be [first, last] frame indices, got {show(frames)}",
                             where + ("frames",))
        a, b = (int(f) for f in frames)
        if not (-FRAME_LIMIT <= a < b <= FRAME_LIMIT):
            raise MorphError(f"{at}frames: [{a}, {b}] must have first < last, within "
                             f"-{FRAME_LIMIT}..{FRAME_LIMIT}", where + ("frames",))
        if segs and a < segs[-1]["frames"][1]:
            raise MorphError(f"{at}frames start at {a}, before the segment ahead ends "
                             f"({segs[-1]['frames'][1]}); segments must follow one another",
                             where + ("frames",))
        ease = item.get("ease", "linear")
        if ease not in MORPH_EASES:
            raise MorphError(f"{at}unknown ease {show(ease)}{suggest(ease, MORPH_EASES)}; use linear or "
                             "smooth", where + ("ease",))
        segs.append({"from": item.get("from", segs[-1]["to"] if segs else None), "to": item["to"],
                     "frames": (a, b), "ease": ease, "where": where})
    return segs, overrides


def _weight(ease: str, u: float) -> float:
    return u * u * (3.0 - 2.0 * u) if ease == "smooth" else u


def _mix(x, y, w: float, kind: str):
    if kind == "step":
        return x if w < 0.5 else y
    if isinstance(x, (list, tuple)):
        return [_mix(p, q, w, kind) for p, q in zip(x, y)]
    if x == y:
        return x
    lo, hi = (x, y) if x < y else (y, x)
    v = min(max(x + (y - x) * w, lo), hi)
    return int(math.floor(v + 0.5)) if kind == "int" else float(v)


class _Param:
    """One param's morph: its value at any frame and its keyframes."""

    def __init__(self, ends: list[tuple], segs: list[dict], kind: str):
        self.ends, self.segs, self.kind = ends, segs, kind   # ends[k] = (from value, to value)

    def at(self, t: int):
        k = max((i for i, s in enumerate(self.segs) if s["frames"][0] <= t), default=None)
        if k is None:
            return value_at(self.ends[0][0], t)
        (a, b), (x, y) = self.segs[k]["frames"], self.ends[k]
        if t > b:
            return value_at(y, t)
        return _mix(value_at(x, t), value_at(y, t), _weight(self.segs[k]["ease"], (t - a) / (b - a)),
                    self.kind)

    def keyframes(self, name: str):
        flat = [v for pair in self.ends for v in pair]
        if all(v == flat[0] for v in flat):
            return flat[0]
        touching = [k for k in range(1, len(self.segs))
                    if self.segs[k]["frames"][0] == self.segs[k - 1]["frames"][1]]
        plain = not any(is_keyframes(v) for v in flat) and all(
            self.ends[k][0] == self.ends[k - 1][1] for k in touching)
        if plain and self.kind == "float":
            return self._linear()
        if plain:
            return self._steps()
        return self._sampled(name)

    def _linear(self):
        out = []
        for k, seg in enumerate(self.segs):
            (a, b), (x, y) = seg["frames"], self.ends[k]
            if k == 0:
                out.append({"frame": a, "value": x})
            elif a > self.segs[k - 1]["frames"][1]:
                out.append({"frame": a, "value": x, "ease": "hold"})
            out.append({"frame": b, "value": y, "ease": seg["ease"]})
        return out

    def _steps(self):
        # Plain ends: the value is monotone inside each segment, so each change is found by bisection.
        out, last = [], None
        for k, seg in enumerate(self.segs):
            a, b = seg["frames"]
            if last is None or self.at(a) != last:
                last = self.at(a)
                out.append({"frame": a, "value": last})
            t = a
            while self.at(b) != last:
                lo, hi = t, b          # at(lo) == last != at(hi): find the first frame that differs
                while hi - lo > 1:
                    mid = (lo + hi) // 2
                    lo, hi = (mid, hi) if self.at(mid) == last else (lo, mid)
                t, last = hi, self.at(hi)
                out.append({"frame": t, "value": last})
                if len(out) > MAX_KEYFRAMES:
                    raise StyleError(f"this morph steps the whole number through more than {MAX_KEYFRAMES} "
                                     "values; morph between closer presets or set the param itself")
        return [dict(kf, ease="hold") if i else kf for i, kf in enumerate(out)]

    def _sampled(self, name: str):
        frames = [s["frames"][e] for s in self.segs for e in (0, 1)]
        frames += [k["frame"] for v in (v for p in self.ends for v in p) if is_keyframes(v) for k in v]
        lo, hi = min(frames), max(frames)
        if hi - lo + 1 > MAX_KEYFRAMES:
            raise StyleError(f"a preset keyframes it, so the morph samples it at every frame of {lo}-{hi}; "
                             f"keep that span within {MAX_KEYFRAMES} frames", name)
        values = [self.at(t) for t in range(lo, hi + 1)]
        if self.kind != "float":
            out = [{"frame": lo, "value": values[0]}]
            out += [{"frame": lo + i, "value": v, "ease": "hold"}
                    for i, v in enumerate(values) if i and v != values[i - 1]]
            return out
        keep = [i for i in range(len(values))
                if i in (0, len(values) - 1) or not values[i - 1] == values[i] == values[i + 1]]
        return [{"frame": lo + i, "value": values[i]} for i in keep]


def _kind(default) -> str:
    def whole(v):
        return isinstance(v, int) and not isinstance(v, bool)

    if isinstance(default, (bool, str)):
        return "step"
    if whole(default) or (isinstance(default, (list, tuple)) and default and all(map(whole, default))):
        return "int"
    return "float" if is_number(default) or isinstance(default, (list, tuple)) else "step"


def compile_morph(segs: list[dict], load: Callable[[object], dict], schema: dict,
                  overrides: dict | None = None, fixed: frozenset = frozenset()) -> dict:
    """Compile checked segments (from :func:`segments_of`) into a style of keyframe lists.

    Parameters
    ----------
    segs : list of dict
        ``{"from", "to", "frames": (a, b), "ease", "where"}`` each.
    load : callable
        ``ref -> validated style`` (every schema param filled in), for a preset name, a file or
        an inline mapping.
    schema : dict
        ``{section: {param: default}}``: a param's default says how it interpolates.
    overrides : dict, optional
        ``{section: {param: value}}`` set beside the morph: these params do not morph.
    fixed : frozenset of str
        Sections read only where the whole clip is computed at once (``select``): these cannot
        change over time, so both ends must agree on them (or an override sets them).

    Returns
    -------
    dict
        ``{section: {param: value or keyframe list}}``, for :func:`mcflow.style.validate`.
    """
    overrides = {s: dict(params) for s, params in sections(overrides or {})}
    styles = []
    for s in segs:
        pair = []
        for end in ("from", "to"):
            try:
                pair.append(load(s[end]))
            except StyleError as e:
                if e.file is None and not isinstance(e, MorphError):
                    e.message = f"morph {end}: {e.message}"
                    e.where = s["where"] + (end,)
                raise
        styles.append(pair)
    out: dict = {}
    for section, defaults in schema.items():
        given = overrides.get(section) or {}
        for p, default in defaults.items():
            if p in given:
                out.setdefault(section, {})[p] = given[p]
                continue
            ends = [(a[section][p], b[section][p]) for a, b in styles]
            value = _Param(ends, segs, _kind(default)).keyframes(f"{section}.{p}")
            if section in fixed and is_keyframes(value):
                values = sorted({show(v) for pair in ends for v in pair})
                raise MorphError(f"style.{section}.{p} is {' in one end of the morph and '.join(values[:2])} "
                                 f"in the other, but the {section} section is chosen once for the whole "
                                 f"clip, so it cannot morph; make the two styles agree on it, or set "
                                 f"{section}: {{{p}: ...}} beside from/to", segs[0]["where"])
            out.setdefault(section, {})[p] = value
    for section, params in overrides.items():   # sections the schema lacks: validate names them
        if section not in schema:
            out[section] = params
    return out
