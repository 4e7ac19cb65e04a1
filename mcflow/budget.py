"""The budget guard: a graph whose declared work is absurd is refused before anything runs.

Checked when a graph loads (:func:`mcflow.spec.parse_graph`), from the declared params and the
validated style alone: nothing is read, decoded or rendered. Every bound sits far above real use
(the shipped graphs and presets use well under a tenth of each) and below where a run would take
hours or fail to allocate. A keyframed value counts at its worst keyframe.

========================  ============================================  ==================
what                      measure                                       at most
========================  ============================================  ==================
a source's frame          ``width x height`` (ops with int params        :data:`MAX_FRAME_PIXELS`
                          ``width`` and ``height``: synthetic, solid)
a source's clip           ``frames x width x height``                    :data:`MAX_SOURCE_PIXELS`
a streak's discs          ``streak.duration / streak.spacing x           :data:`MAX_STREAK_DISCS`
                          (1 + streak.secondary)``: discs per px/frame
                          the feature moves
ghosting lines            ``streak.duration / ghost.interval`` per       :data:`MAX_GHOST_LINES`
                          streak
========================  ============================================  ==================

``read_video`` sources are checked when their file is opened (its size is not in the graph).
Pure: stdlib only, plus :func:`mcflow.style.is_keyframes`.
"""

from __future__ import annotations

from .keyframes import is_keyframes

MAX_FRAME_PIXELS = 8192 * 8192      # 67 Mpx, 200 MB as RGB: an 8K UHD frame is 33 Mpx
MAX_SOURCE_PIXELS = 3 * 10**10      # ~100000 frames of 640x360, ~14000 of 1080p: hours of tracking
MAX_STREAK_DISCS = 5000             # the presets use 12-96
MAX_GHOST_LINES = 512               # mcflow.cues.streaks.ghost_times draws no more than this
MIN_SPACING = 0.25                  # px; streak_discs never spaces discs closer
MIN_INTERVAL = 1 / 64               # frames; ghost_times never spaces lines closer


class BudgetError(ValueError):
    """Declared work beyond a bound; ``str()`` is one line with the numbers and what to lower."""


def _whole(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def check_source(params: dict) -> None:
    """Refuse a frame or clip too large to process, from a source op's resolved params."""
    w, h, n = params.get("width"), params.get("height"), params.get("frames")
    if not (_whole(w) and _whole(h)):
        return
    if w * h > MAX_FRAME_PIXELS:
        raise BudgetError(f"one {w}x{h} frame is {w * h / 1e6:.0f} million pixels; mcflow handles at most "
                          f"{MAX_FRAME_PIXELS / 1e6:.0f} million (8192x8192) per frame: lower width or height")
    if _whole(n) and n * w * h > MAX_SOURCE_PIXELS:
        raise BudgetError(f"{n} frames of {w}x{h} are {n * w * h:.2g} pixels; mcflow processes at most "
                          f"{MAX_SOURCE_PIXELS:.0e} from one source (e.g. {MAX_SOURCE_PIXELS // (1920 * 1080)} "
                          "frames of 1920x1080): lower frames, width or height")


def _values(section: dict, name: str) -> list:
    v = section.get(name)
    return [k["value"] for k in v] if is_keyframes(v) else [v]


def _worst(section: dict, name: str, pick, default):
    nums = [v for v in _values(section, name) if isinstance(v, (int, float)) and not isinstance(v, bool)]
    return pick(nums) if nums else default


def check_style(style: dict) -> None:
    """Refuse a validated style whose streaks or ghosting lines would be absurdly many."""
    st, gh = style.get("streak") or {}, style.get("ghost") or {}
    duration = max(_worst(st, "duration", max, 1), 1)
    if _worst(st, "opacity", max, 1) > 0 and _worst(st, "width", max, 1) > 0:
        spacing = max(_worst(st, "spacing", min, 1.0), MIN_SPACING)
        secondary = _worst(st, "secondary", max, 0)
        discs = duration / spacing * (1 + secondary)
        if discs > MAX_STREAK_DISCS:
            raise BudgetError(f"a streak would lay {discs:.0f} discs per px/frame of motion (streak.duration "
                              f"{duration:g} / streak.spacing {spacing:g} x (1 + streak.secondary {secondary:g})); "
                              f"at most {MAX_STREAK_DISCS}: shorten streak.duration, widen streak.spacing or "
                              "draw fewer secondary streaks")
    if any(v is True for v in _values(gh, "enabled")):
        interval = max(_worst(gh, "interval", min, 1.0), MIN_INTERVAL)
        lines = duration / interval
        if lines > MAX_GHOST_LINES:
            raise BudgetError(f"ghosting would draw {lines:.0f} lines per streak (streak.duration {duration:g} / "
                              f"ghost.interval {interval:g}); the renderer draws at most {MAX_GHOST_LINES}: raise "
                              "ghost.interval or shorten streak.duration")
