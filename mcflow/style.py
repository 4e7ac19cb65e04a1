"""Styles: ``--set`` overrides, merging and validation against the schema (``styles/default.yaml``).

Preset files are read by :mod:`mcflow.presets`.

A *style* is a plain nested dict ``{section: {param: value}}`` (sections such as ``streak``,
``ghost``, ``echo``, ``select``, ``deform``). A value is either plain (a number, a bool, a string,
or a list of numbers such as an RGB colour in 0..1) or a *keyframe list*
``[{frame: 0, value: 2}, {frame: 90, value: 8, ease: smooth}]``. Keyframes let a style move
through the paper's parameter space over time (Sec. 5: "interpolating between points in this
parameter space, gradually changing the appearance of motion cues over time").

Keyframes and their interpolation live in :mod:`mcflow.keyframes` (re-exported here).

Numbers
-------
NaN and infinities are never a style value. A whole-number float (``1e3``) is accepted where an
integer is expected and stored as the int. :func:`validate` checks each param against its range
(``ranges``: ``{section: {param: (lo, hi)}}``, inclusive, per component for colours, keyframe
values included); an integer param without one stays within +-:data:`INT_LIMIT`.

This module is pure: stdlib and PyYAML only, no engine imports.
"""

from __future__ import annotations

import copy

from .keyframes import (  # noqa: F401 - re-exported: the style API keeps its keyframe functions
    EASES,
    FRAME_LIMIT,
    MAX_KEYFRAMES,
    StyleError,
    changed_frames,
    changed_params,
    check_keyframes,
    format_ranges,
    frame_ranges,
    is_finite_value,
    keeps_ints,
    is_keyframes,
    is_number,
    is_time_varying,
    is_whole,
    looks_like_keyframes,
    resolve,
    sections,
    show,
    suggest,
    value_at,
    value_kind,
)

INT_LIMIT = 2**31 - 1      # ints reach C code (OpenCV, GL) as 32-bit values
def _fmt(x) -> str:
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e15 else f"{x:g}"


def check_range(value, bounds, path: str | None, what: str = "") -> None:
    """Raise StyleError unless the number ``value`` (or each number of a list) lies in ``bounds``.

    ``bounds`` is ``(lo, hi)``, inclusive: ints for an integer param, floats for a number; ``what``
    prefixes the message (``"keyframe 2: "``). Values that are not numbers are left to the type
    check.
    """
    lo, hi = bounds
    items = value if isinstance(value, (list, tuple)) else [value]
    if all(lo <= c <= hi for c in items if is_number(c)):
        return
    each = "each component " if isinstance(value, (list, tuple)) else ""
    kind = "an integer" if isinstance(lo, int) and isinstance(hi, int) else "a number"
    raise StyleError(f"{what}{each}must be {kind} in [{_fmt(lo)}, {_fmt(hi)}], got {show(value)}", path)


def check_style_value(value, path: str) -> None:
    if looks_like_keyframes(value):
        check_keyframes(value, path)
    elif value_kind(value) is None:
        raise StyleError(f"{show(value)} is not a style value; use a number, true/false, a string, "
                         "a list of numbers, or keyframes [{frame: 0, value: ...}, ...]", path)
    elif not is_finite_value(value):
        raise StyleError(f"{show(value)} is not a finite number; NaN and infinity are not accepted", path)


def merge(base: dict, override: dict) -> dict:
    """Section-wise deep merge: params of ``override`` replace those of ``base``; a new dict."""
    out = {s: copy.deepcopy(params) for s, params in sections(base)}
    for section, params in sections(override):
        out.setdefault(section, {}).update(copy.deepcopy(params))
    return out


def set_value(style: dict, dotted: str, value) -> dict:
    """Return a copy of ``style`` with ``dotted`` (``"streak.width"``) set to ``value``.

    ``value`` is a Python value (the caller parses ``--set`` text with :func:`mcflow.safeyaml.load`).
    """
    parts = dotted.split(".")
    if len(parts) != 2 or not all(parts):
        raise StyleError(f"{show(dotted)} is not section.param; write e.g. --set style.streak.width=6")
    check_style_value(value, dotted)
    out = merge(style, {})
    out.setdefault(parts[0], {})[parts[1]] = copy.deepcopy(value)
    return out


def _type_name(default) -> str:
    if isinstance(default, (list, tuple)):
        return f"a list of {len(default)} numbers" if default else "a list of numbers"
    names = ((bool, "true or false"), (int, "an integer"), (float, "a number"), (str, "a string"))
    return next((n for t, n in names if isinstance(default, t)), f"a {type(default).__name__}")


def _int_list(default) -> bool:
    return bool(default) and all(isinstance(c, int) and not isinstance(c, bool) for c in default)


def _coerce(value, default, path: str, what: str = "", bounds=None):
    """Check ``value`` against the type of ``default`` and ``bounds``; return it normalised
    (ints -> floats for a float param, whole floats -> ints for an integer one)."""
    ok, hint, out = False, "", value
    if default is None:
        check_style_value(value, path)
        return copy.deepcopy(value)
    if isinstance(default, bool):
        ok = isinstance(value, bool)
    elif isinstance(default, int):
        ok = is_whole(value)
        out = int(value) if ok else value
        bounds = bounds or (-INT_LIMIT, INT_LIMIT)
        if is_number(value):
            hint = "; write a whole number" if is_finite_value(value) else "; NaN and infinity are not accepted"
    elif isinstance(default, float):
        ok = is_number(value) and is_finite_value(value)
        out = float(value) if ok else value
    elif isinstance(default, str):
        ok = isinstance(value, str)
        if isinstance(value, bool):
            hint = "; YAML reads bare yes/no/on/off/true/false as booleans, so quote the word"
    elif isinstance(default, (list, tuple)):
        ok = (isinstance(value, (list, tuple)) and all(is_number(c) for c in value)
              and is_finite_value(value) and (not default or len(value) == len(default)))
        if ok:
            ints = _int_list(default)
            ok = not ints or all(is_whole(c) for c in value)
            out = [int(c) if ints else float(c) for c in value]
            bounds = bounds or ((-INT_LIMIT, INT_LIMIT) if ints else None)
    else:
        ok = isinstance(value, type(default))
    if not ok:
        if (is_number(value) or isinstance(value, (list, tuple))) and not is_finite_value(value):
            hint = "; NaN and infinity are not accepted"
        raise StyleError(f"{what}expected {_type_name(default)} (default {default!r}), "
                         f"got {show(value)}{hint}", path)
    if bounds is not None and (is_number(out) or isinstance(out, list)):
        check_range(out, bounds, path, what)
    return out


def _validate_param(value, default, path: str, bounds=None):
    if not looks_like_keyframes(value):
        return _coerce(value, default, path, bounds=bounds)
    check_keyframes(value, path)
    keyframes = []
    for i, k in enumerate(value):
        try:
            v = _coerce(k["value"], default, path, f"keyframe {i + 1}: ", bounds)
        except StyleError as e:
            e.item = i
            raise
        kf = {"frame": int(k["frame"]), "value": v}
        if "ease" in k:
            kf["ease"] = k["ease"]
        keyframes.append(kf)
    int_typed = (isinstance(default, int) and not isinstance(default, bool)) or (
        isinstance(default, (list, tuple)) and _int_list(default))
    if int_typed and not keeps_ints(keyframes):
        raise StyleError("takes whole numbers, so its keyframes cannot be interpolated; "
                         "add ease: hold to every keyframe after the first", path)
    return keyframes


def validate(style: dict, schema: dict, ranges: dict | None = None) -> dict:
    """Check ``style`` against ``schema`` and return the full style with defaults filled in.

    Parameters
    ----------
    style : dict
        ``{section: {param: value}}``; values plain or keyframe lists.
    schema : dict
        ``{section: {param: default}}``; the default's type is the param's type (a float param
        accepts ints, an integer param whole floats; a list default requires a list of the same
        length; None accepts any value).
    ranges : dict, optional
        ``{section: {param: (lo, hi)}}``: inclusive bounds of numeric params (each component of
        a list), checked on plain values and on every keyframe value.

    Returns
    -------
    dict
        A new style holding every schema section and param. Numbers given for float params are
        stored as floats (also inside keyframes), so ``6`` and ``6.0`` hash alike downstream.
    """
    given = dict(sections(style))
    for section in given:
        if section not in schema:
            raise StyleError(f"unknown style section {section!r}{suggest(section, schema)}; "
                             f"sections are: {', '.join(map(str, schema))}", str(section))
    out = {}
    for section, defaults in schema.items():
        params = given.get(section, {})
        for p in params:
            if p not in defaults:
                hint = suggest(p, defaults)
                elsewhere = [f"{s}.{p}" for s in schema if p in schema[s]]
                if not hint and elsewhere:
                    hint = f" (did you mean {elsewhere[0]!r}?)"
                raise StyleError(f"unknown parameter {p!r} in section {section!r}{hint}; "
                                 f"its parameters are: {', '.join(map(str, defaults))}",
                                 f"{section}.{p}")
        bounds = (ranges or {}).get(section, {})
        out[section] = {
            p: _validate_param(params[p], d, f"{section}.{p}", bounds.get(p)) if p in params
            else copy.deepcopy(d)
            for p, d in defaults.items()}
    return out
