"""Keyframes: a style or param value that changes over time, and its value at frame ``t``.

A value is either plain (a number, a bool, a string, or a list of numbers such as an RGB colour in
0..1) or a *keyframe list* ``[{frame: 0, value: 2}, {frame: 90, value: 8, ease: smooth}]``.
Keyframes let a style move through the paper's parameter space over time (Sec. 5: "interpolating
between points in this parameter space, gradually changing the appearance of motion cues over
time").

Interpolation rules
-------------------
- The ease on keyframe k governs the segment from keyframe k-1 to k: ``linear`` (the default)
  lerps, ``smooth`` uses smoothstep ``3u^2 - 2u^3``, ``hold`` keeps keyframe k-1's value up to
  (not including) frame k.
- Before the first keyframe the first value applies; after the last, the last value.
- Lists of numbers interpolate component-wise.
- Result type depends on the keyframe list, never on t (so a frame's resolved params hash the
  same way whatever frame it is): numeric keyframes give floats, except when every value is an
  int (or list of ints) and every keyframe after the first is ``hold``, which gives ints. Bools
  and strings never interpolate: they always step like ``hold``.

Pure (stdlib only): the engine resolves per-frame params with it; :mod:`mcflow.style` (the style
schema, presets' merging, ``--set``) stands on it.
"""

from __future__ import annotations

import bisect
import copy
import difflib
import math
import operator
from collections.abc import Iterable

EASES = ("linear", "smooth", "hold")
_KEYFRAME_KEYS = ("frame", "value", "ease")
_MISSING = object()
FRAME_LIMIT = 10**9        # a keyframe's frame index, in either direction
MAX_KEYFRAMES = 1000       # per param: each frame's value is looked up among them (O(count) per frame)


class StyleError(ValueError):
    """A style is missing, malformed or invalid; ``str(e)`` is one line saying where and how to fix.

    ``path`` is the dotted parameter (``"streak.width"``) or None; ``file`` and ``line`` are set
    when the problem was found in a YAML file.
    """

    def __init__(self, message: str, path: str | None = None):
        super().__init__(message)
        self.message, self.path = message, path
        self.file: str | None = None
        self.line: int | None = None
        self.item: int | None = None  # keyframe index, so a loader can point at its line

    def __str__(self) -> str:
        where = f"{self.file}:{self.line}: " if self.line else f"{self.file}: " if self.file else ""
        text = where + (f"style.{self.path}: " if self.path else "") + self.message
        return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)   # always one line

    def __reduce__(self):
        # Keep path/file/line across process-pool pickling.
        return (type(self), (self.message, self.path), self.__dict__)


def suggest(word, options) -> str:
    match = difflib.get_close_matches(str(word)[:100], [str(o) for o in options], n=1, cutoff=0.6)
    return f" (did you mean {match[0]!r}?)" if match else ""


def show(value) -> str:
    """``repr(value)``, cut to one short line."""
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def value_kind(v) -> str | None:
    """Describe a plain value's type (used for 'mixed types' checks), or None if not plain."""
    if isinstance(v, bool):
        return "true/false"
    if is_number(v):
        return "a number"
    if isinstance(v, str):
        return "a string"
    if isinstance(v, (list, tuple)) and all(is_number(c) for c in v):
        return f"a list of {len(v)} numbers"
    return None


def _finite1(c) -> bool:
    try:
        return math.isfinite(c)
    except OverflowError:   # an int too large for a float
        return False


def is_finite_value(v) -> bool:
    return all(_finite1(c) for c in (v if isinstance(v, (list, tuple)) else [v]) if is_number(c))


def is_whole(v) -> bool:
    """An int, or a float holding a whole number (``1e3``): what an integer param accepts."""
    return is_number(v) and _finite1(v) and (isinstance(v, int) or float(v).is_integer())


def looks_like_keyframes(value) -> bool:
    # Any dict inside a list means the user meant keyframes; check_keyframes says what is wrong.
    return isinstance(value, list) and any(isinstance(k, dict) for k in value)


def is_keyframes(value) -> bool:
    """True if ``value`` is a non-empty list of dicts each having ``frame`` and ``value``."""
    return (isinstance(value, list) and len(value) > 0
            and all(isinstance(k, dict) and "frame" in k and "value" in k for k in value))


def _kf_error(message: str, path: str | None, item: int) -> StyleError:
    err = StyleError(message, path)
    err.item = item
    return err


def check_keyframes(value, path: str) -> None:
    """Raise StyleError unless ``value`` is a well-formed keyframe list.

    Checks: a non-empty list of at most :data:`MAX_KEYFRAMES` mappings; only the keys frame, value,
    ease; integer frames (a whole float such as ``1e3`` counts) in strictly increasing order; a
    known ease; one value type throughout (all numbers, all true/false, all strings, or all lists
    of the same length), finite numbers; bools and strings only with ``ease: hold`` (or no ease).
    """
    if not isinstance(value, list) or not value:
        raise StyleError("a keyframe list must be a non-empty list like "
                         "[{frame: 0, value: 2}, {frame: 90, value: 8}]", path)
    if len(value) > MAX_KEYFRAMES:
        raise StyleError(f"{len(value)} keyframes; a param takes at most {MAX_KEYFRAMES} (interpolation "
                         "fills the frames between them)", path)
    prev = first_kind = None
    for i, k in enumerate(value):
        at = f"keyframe {i + 1}"
        if not isinstance(k, dict):
            raise _kf_error(f"{at} is {show(k)}, not a mapping; write {{frame: F, value: V}}", path, i)
        for key in k:
            if key not in _KEYFRAME_KEYS:
                raise _kf_error(f"{at} has unknown key {key!r}{suggest(key, _KEYFRAME_KEYS)}; "
                                "keyframe keys are frame, value and ease", path, i)
        for key in ("frame", "value"):
            if key not in k:
                raise _kf_error(f"{at} has no {key!r}; write {{frame: F, value: V}}", path, i)
        frame = k["frame"]
        if not is_whole(frame):
            raise _kf_error(f"{at}: frame must be an integer frame index, got {show(frame)}", path, i)
        if abs(frame) > FRAME_LIMIT:
            raise _kf_error(f"{at}: frame {show(frame)} is out of reach; keyframe frames lie within "
                            f"-{FRAME_LIMIT}..{FRAME_LIMIT}", path, i)
        if prev is not None and frame <= prev:
            raise _kf_error(f"{at}: frame {frame} is not after frame {prev}; keyframe frames "
                            "must strictly increase", path, i)
        prev = frame
        ease = k.get("ease", "linear")
        if ease not in EASES:
            raise _kf_error(f"{at}: unknown ease {ease!r}{suggest(ease, EASES)}; "
                            "use linear, smooth or hold", path, i)
        v = k["value"]
        kind = value_kind(v)
        if kind is None:
            raise _kf_error(f"{at}: value {show(v)} cannot be keyframed; use a number, true/false, "
                            "a string or a list of numbers", path, i)
        if not is_finite_value(v):
            raise _kf_error(f"{at}: value {show(v)} is not a finite number; NaN and infinity are not "
                            "accepted", path, i)
        if first_kind is not None and kind != first_kind:
            raise _kf_error(f"{at}: value {show(v)} is {kind} but keyframe 1 is {first_kind}; "
                            "all keyframes of one parameter need the same type", path, i)
        first_kind = kind
        if i > 0 and "ease" in k and ease != "hold" and kind in ("true/false", "a string"):
            raise _kf_error(f"{at}: {kind} values cannot be interpolated with ease {ease}; "
                            "use ease: hold or leave ease out", path, i)


def keeps_ints(keyframes) -> bool:
    def all_int(v):
        items = v if isinstance(v, (list, tuple)) else [v]
        return all(isinstance(c, int) and not isinstance(c, bool) for c in items)

    return (all(all_int(k["value"]) for k in keyframes)
            and all(k.get("ease", "linear") == "hold" for k in keyframes[1:]))


def _mix(a, b, w: float) -> float:
    if a == b:
        return float(a)
    # Clamped so rounding can never step outside the two keyframe values.
    lo, hi = (a, b) if a < b else (b, a)
    return float(min(max(a + (b - a) * w, lo), hi))


def _as_result(v, ints: bool):
    if isinstance(v, (bool, str)):
        return v
    cast = int if ints else float
    return [cast(c) for c in v] if isinstance(v, (list, tuple)) else cast(v)


def _value_at(value, t, path):
    if looks_like_keyframes(value):
        check_keyframes(value, path)
    if not is_keyframes(value):
        return value
    t = operator.index(t)
    frames = [k["frame"] for k in value]
    i = bisect.bisect_right(frames, t)  # value[i-1].frame <= t < value[i].frame
    if i == 0 or i == len(value):
        v = value[min(i, len(value) - 1)]["value"]
    else:
        a, b = value[i - 1], value[i]
        ease = b.get("ease", "linear")
        va, vb = a["value"], b["value"]
        if ease == "hold" or t == a["frame"] or isinstance(va, (bool, str)):
            v = va
        else:
            u = (t - a["frame"]) / (b["frame"] - a["frame"])
            w = u * u * (3.0 - 2.0 * u) if ease == "smooth" else u
            v = [_mix(x, y, w) for x, y in zip(va, vb)] if isinstance(va, (list, tuple)) \
                else _mix(va, vb, w)
    return _as_result(v, keeps_ints(value))


def value_at(value, t: int):
    """Evaluate a parameter at frame ``t``.

    Parameters
    ----------
    value : plain value or keyframe list
        A plain value is returned as it is.
    t : int
        Frame index.

    Returns
    -------
    The keyframed value at ``t`` (float, list of floats, or int/bool/str per the module rules).
    """
    return _value_at(value, t, None)


def sections(style, what="style"):
    if not isinstance(style, dict):
        raise StyleError(f"a {what} must be a mapping of sections like "
                         f"{{streak: {{width: 4}}}}, got {show(style)}")
    for section, params in style.items():
        if params is not None and not isinstance(params, dict):
            raise StyleError(f"section {section!r} must be a mapping of parameters like "
                             f"{section}: {{width: 4}}, got {show(params)}", str(section))
        yield section, params or {}


def resolve(style: dict, t: int) -> dict:
    """Return ``style`` with every keyframed value evaluated at frame ``t`` (a new plain dict)."""
    return {s: {p: copy.deepcopy(_value_at(v, t, f"{s}.{p}")) for p, v in params.items()}
            for s, params in sections(style)}


def _leaves(style):
    return {(s, p): v for s, params in sections(style) for p, v in params.items()}


def changed_params(old: dict, new: dict) -> list[str]:
    """Dotted names (``"streak.width"``) of the params whose values differ between two styles."""
    a, b = _leaves(old), _leaves(new)
    keys = sorted(set(a) | set(b), key=lambda k: (str(k[0]), str(k[1])))
    return [f"{s}.{p}" for s, p in keys if a.get((s, p), _MISSING) != b.get((s, p), _MISSING)]


def changed_frames(old, new, frames: Iterable[int]) -> list[int]:
    """Frames at which ``old`` and ``new`` evaluate differently.

    Works on single values (plain or keyframes) and on whole style dicts; a param present on
    only one side counts as changed everywhere.

    Parameters
    ----------
    old, new : value, keyframe list, or style dict
    frames : iterable of int
        Frame indices to test, e.g. ``range(n_frames)``.

    Returns
    -------
    list of int
        The frames of ``frames`` (in their order) where ``value_at(old, t) != value_at(new, t)``.
    """
    if isinstance(old, dict) and isinstance(new, dict):
        a, b = _leaves(old), _leaves(new)
        pairs = [(a.get(k, _MISSING), b.get(k, _MISSING)) for k in set(a) | set(b)
                 if a.get(k, _MISSING) != b.get(k, _MISSING)]
    else:
        pairs = [(old, new)] if old != new else []
    if not pairs:
        return []

    def at(v, t):
        return v if v is _MISSING else value_at(v, t)

    return [t for t in frames if any(at(x, t) != at(y, t) for x, y in pairs)]


def frame_ranges(frames: Iterable[int]) -> list[tuple[int, int]]:
    """Compress frame indices into inclusive runs: [1, 2, 3, 7] -> [(1, 3), (7, 7)]."""
    runs: list[tuple[int, int]] = []
    for f in sorted(set(frames)):
        if runs and f == runs[-1][1] + 1:
            runs[-1] = (runs[-1][0], f)
        else:
            runs.append((f, f))
    return runs


def format_ranges(ranges: Iterable[tuple[int, int]]) -> str:
    """Write runs as ``"40-80, 95"`` (an empty string when there are none)."""
    return ", ".join(f"{a}" if a == b else f"{a}-{b}" for a, b in ranges)


def is_time_varying(value) -> bool:
    """True for a keyframe list holding at least two distinct values."""
    return is_keyframes(value) and any(k["value"] != value[0]["value"] for k in value)


