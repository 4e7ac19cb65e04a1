"""Style presets: YAML files of style sections, found by name in ``styles/`` or by path.

A preset may name another with ``base:``; it is deep-merged over it (cycles are errors).
Errors carry the file and line.  Files are read by :mod:`mcflow.safeyaml`.  ``styles/default.yaml``
is the style schema (section -> param -> default); :data:`RANGES` bounds its numeric params, and
is checked here on every file loaded (so an error names the style file's line) and again by
:func:`mcflow.style.validate`.  Pure: stdlib and PyYAML only.
"""

from __future__ import annotations

from pathlib import Path

from mcflow.reads import note_read
from mcflow.resources import data_dir
from mcflow.safeyaml import YamlError, line_of, load, read_text
from mcflow.style import StyleError, check_range, check_style_value, is_keyframes, merge, sections, suggest

MAX_BASES = 32   # base: files one style may inherit through (the presets use 2)
_UNIT = (0.0, 1.0)
# Inclusive bounds of every numeric param of default.yaml (ints for integer params, floats for
# numbers; a colour's bounds hold for each component). They keep the renderer bounded and sit
# well outside what a style needs: the presets use a tenth of each span or less.
RANGES: dict[str, dict[str, tuple]] = {
    "streak": {
        "width": (0.0, 256.0),        # px; a disc's quad is width^2 pixels of fill
        "duration": (1, 1000),        # frames; streak_discs treats anything below 1 as 1
        "color": _UNIT,
        "opacity": _UNIT,
        "size_decay": _UNIT,
        "alpha_decay": _UNIT,
        "spacing": (0.25, 100.0),     # px; streak_discs never spaces discs closer than 0.25
        "secondary": (0, 16),         # each one is a whole extra sweep of discs
        "jitter": (0.0, 100.0),       # px
        "fade_in": (0.0, 1000.0),     # frames
        "fade_out": (0.0, 1000.0),    # frames
    },
    "ghost": {
        "interval": (1 / 64, 1000.0),  # frames; ghost_times never spaces lines closer than 1/64
        "spacing_px": (0.0, 1000.0),  # px; 0 = by interval; ghost_times_along draws at most 512 lines
        "thickness": (0.0, 64.0),     # px
        "opacity": _UNIT,
        "decay": _UNIT,
        "speed_threshold": _UNIT,
        "color": _UNIT,
    },
    "echo": {
        "count": (0, 64),             # each echo is a whole outline per frame
        "interval": (1, 1000),        # frames
        "spacing": (0.0, 100.0),      # feature sizes; 0 = by interval
        "opacity": _UNIT,
        "decay": _UNIT,
        "thickness": (0.0, 64.0),     # px
        "color": _UNIT,
    },
    "select": {                       # weights of Eq. (3): non-negative, the presets use <= 10
        "alpha": (0.0, 10000.0),
        "beta": (0.0, 10000.0),
        "gamma": (0.0, 10000.0),
        "delta": (0.0, 10000.0),
        "zeta": (0.0, 10000.0),
        "w": (1.0, 200.0),            # px; the overlap lattice cuts each disc into max(8, w) lines
        "lower_bound": (-1e6, 1e6),
    },
    "smear": {                        # read by the cell compositor
        "frames": (0.0, 16.0),        # frames of the path the cell is averaged over
        "samples": (1, 64),           # copies of the cell, each a warp of its box
    },
    "deform": {                       # read by the cell compositor's warp meshes (Sec. 4.2)
        "squash": (0.0, 10.0),
        "v_min": (0.0, 1000.0),       # px/frame
        "v_max": (0.0, 1000.0),       # px/frame
        "extent": (0.0, 100.0),
        "drag_mass": (0.0, 1000.0),   # px
        "rigidity": (0.01, 100.0),    # an exponent > 0
    },
}


def preset_names() -> list[str]:
    """Names of the style presets shipped in ``styles/`` (file stems, sorted)."""
    return sorted(p.stem for p in data_dir("styles").glob("*.yaml"))


def _find(ref: str, relative_to: Path | None) -> Path:
    if not ref.endswith((".yaml", ".yml")) and "/" not in ref and "\\" not in ref:
        path = data_dir("styles") / f"{ref}.yaml"
        if not path.is_file():
            names = preset_names()
            raise StyleError(f"no style preset named {ref!r}{suggest(ref, names)}; presets are: "
                             f"{', '.join(names)} (or give the path of a .yaml file)")
        return path
    try:
        path = Path(ref).expanduser()
        if not path.is_absolute() and relative_to is not None:
            base = Path(relative_to)
            path = (base.parent if base.is_file() else base) / path
        if path.is_dir():
            raise StyleError(f"style file {str(path)!r} is a folder; give the path of a .yaml file")
        found = path.is_file()
    except (OSError, ValueError, RuntimeError) as e:   # NUL bytes, over-long names, ~nobody
        raise StyleError(f"cannot use {ref[:80]!r} as a style file: {getattr(e, 'strerror', None) or e}") from None
    if not found:
        hint = ""
        if Path(ref).stem in preset_names():
            hint = f"; for the preset write {Path(ref).stem!r} without folder or suffix"
        raise StyleError(f"style file {str(path)!r} not found{hint}")
    return path


def _at(err: StyleError, file: Path, line: int | None) -> StyleError:
    if err.file is None:
        err.file, err.line = str(file), line
    return err


def _read(path: Path) -> tuple[dict, dict]:
    """(data, lines) of a style file; duplicated keys are errors (a style edit would be lost)."""
    try:
        doc = load(read_text(path, "style file"))
    except YamlError as e:
        raise _at(StyleError(e.message), path, e.line) from None
    if doc.data is None:
        return {}, doc.lines
    if not isinstance(doc.data, dict):
        raise _at(StyleError("a style file must be a mapping of sections, like "
                             "'streak: {width: 4}'"), path, 1)
    return dict(doc.data), doc.lines


def check_ranges(section: str, param: str, value) -> None:
    """Raise StyleError if a number of ``value`` (plain or keyframed) is outside :data:`RANGES`."""
    bounds = RANGES.get(section, {}).get(param)
    if bounds is None:
        return
    path = f"{section}.{param}"
    if not is_keyframes(value):
        check_range(value, bounds, path)
        return
    for i, k in enumerate(value):
        try:
            check_range(k["value"], bounds, path, f"keyframe {i + 1}: ")
        except StyleError as e:
            e.item = i
            raise


def _load(ref: str, relative_to: Path | None, chain: tuple[Path, ...]) -> dict:
    if len(chain) >= MAX_BASES:
        raise StyleError(f"style files inherit through more than {MAX_BASES} base: files; shorten the chain")
    path = _find(ref, relative_to)
    note_read(path)   # a graph's inputs include its style files (outputs may not overwrite them)
    key = path.resolve()
    if key in chain:
        names = " -> ".join(p.name for p in chain[chain.index(key):] + (key,))
        raise StyleError(f"style files inherit in a cycle ({names}); remove one of the base: lines")
    data, lines = _read(path)
    has_base, base_ref = "base" in data, data.pop("base", None)
    try:
        style = {s: dict(params) for s, params in sections(data, "style file")}
        for section, params in style.items():
            for p, v in params.items():
                if not isinstance(p, str):
                    raise StyleError(f"parameter name {p!r} must be a word", str(section))
                try:
                    check_style_value(v, f"{section}.{p}")
                    check_ranges(section, p, v)
                except StyleError as e:
                    keys = [section, p] + ([e.item] if e.item is not None else [])
                    raise _at(e, path, line_of(lines, keys)) from None
    except StyleError as e:
        raise _at(e, path, line_of(lines, [e.path.split(".")[0]] if e.path else [])) from None
    if not has_base:
        return style
    try:
        if not isinstance(base_ref, str) or not base_ref:
            raise StyleError(f"base: must name a preset or a .yaml file, got {base_ref!r}")
        base = _load(base_ref, path.parent, chain + (key,))
    except StyleError as e:
        raise _at(e, path, line_of(lines, ["base"])) from None
    return merge(base, style)


def load_style(ref: str, *, relative_to: Path | None = None) -> dict:
    """Load a style: a preset name (``"streaks"``) or the path of a YAML file.

    Parameters
    ----------
    ref : str
        A bare name is a preset in ``styles/``; anything ending in ``.yaml``/``.yml`` or holding
        a slash is a file path.
    relative_to : pathlib.Path, optional
        Folder (or a file, whose folder is used) that a relative path is taken from; the current
        directory when None. A file's own ``base:`` is taken relative to that file.

    Returns
    -------
    dict
        ``{section: {param: value}}``, the ``base:`` chain deep-merged beneath the file's own
        sections. Keyframes are checked; types are checked later by :func:`validate`.
    """
    return _load(ref, relative_to, ())
