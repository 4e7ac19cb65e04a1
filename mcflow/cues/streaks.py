"""What the augmentation cues of frame ``t`` are made of (paper Sec. 4.1): disc sweeps for streak
lines, polylines for ghosting lines and futurist echoes.

The geometry lives in compensated coordinates (:mod:`mcflow.cues.model`); every function takes
``to_image``, the 3x3 map from compensated pixels to frame t's pixels (the inverse of frame t's
camera homography), and returns frame-t pixels ready for :class:`mcflow.render.layer.CueLayer`.
Colours are straight RGBA in 0..1.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..vision.lcat import apply
from .model import SmoothSection
from .options import EchoStyle, GhostStyle, StreakStyle

_GHOST_SPACING = 3.0   # px between ghosting-line vertices along the trailing edge


def streak_window(section: SmoothSection, t: float, duration: float,
                  fade_out: float = 0.0, end: float | None = None) -> tuple[float, float] | None:
    """The frames a streak of ``section`` spans at frame ``t``: ``(max(g'(0), t - Delta), t)``.

    The section's curve exists only over its duration ``[g'(0), g'(1)]`` (Sec. 4.1), so its streak
    is drawn only then (None before the section starts and at its first frame), and for
    ``fade_out`` frames after it ends: as a stroke ends, the streak keeps its last curve, its
    head at ``g'(1)``, and shortens from the tail until it is gone at ``g'(1) + fade_out``.
    ``end``, where given, is taken for ``g'(1)``: the last frame the streak follows the feature.
    """
    t0, t1 = float(section.t0), float(section.t1 if end is None else end)
    if t0 < t <= t1:
        return max(t0, t - float(duration)), float(t)
    if t1 < t < t1 + fade_out and t1 > t0:
        lo = max(t0, t1 - float(duration))
        return lo + (t1 - lo) * (t - t1) / fade_out, t1
    return None


def streak_fade(section: SmoothSection, t: float, fade_in: float, fade_out: float,
                end: float | None = None) -> float:
    """What a streak's opacity is multiplied by at frame ``t``: rising from 0 to 1 over the first
    ``fade_in`` frames of its section, falling from 1 to 0 over the ``fade_out`` frames after it
    ends (:func:`streak_window`, ``end`` as there); 1 between, 0 outside."""
    t0, t1 = float(section.t0), float(section.t1 if end is None else end)
    if t <= t0:
        return 0.0
    if t > t1:
        return max(0.0, 1.0 - (t - t1) / fade_out) if fade_out > 0 else 0.0
    return min(1.0, (t - t0) / fade_in) if fade_in > 0 else 1.0


def moving_along(section: SmoothSection, t: int, velocity: np.ndarray) -> bool:
    """Whether the feature's motion into frame ``t`` (``velocity``, compensated px/frame) still
    follows the section at its head: a section that ends one frame after a bounce would otherwise
    draw its streak ahead of the feature for that frame."""
    head = section.G(section.g(np.array([t - 1.0, float(t)])))
    return float(np.dot(head[1] - head[0], velocity)) >= 0.0


def streak_discs(section: SmoothSection, t: int, style: StreakStyle, to_image: np.ndarray, *,
                 seed: int = 0, end: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The discs of one section's streak (and its secondary streaks) at frame ``t``.

    The disc is swept backward in time from ``G(g(t))`` to ``G(g(max(g'(0), t - Delta)))``
    every ``spacing_px``; a disc laid down ``a`` frames ago (``a = t - g'(s)``) has diameter
    ``width_px (1 - size_decay a / Delta)`` and opacity ``opacity (1 - alpha_decay a / Delta)``,
    times the streak's fade in or out (:func:`streak_fade`).
    ``secondary`` fainter, thinner copies are offset by up to ``jitter_px`` across the section
    and up to ``jitter_px / 2`` frames in time, with a slow wobble (deterministic from ``seed``):
    the sketchy or turbulent look.

    Parameters
    ----------
    section : the smooth section (compensated coordinates).
    t : frame index.
    style : the ``streak`` style section resolved at ``t``.
    to_image : (3, 3) compensated -> frame-t pixels.
    seed : varies the secondary streaks between sections.
    end : the frame the streak ends at, if before the section's last (:func:`streak_window`).

    Returns
    -------
    centers (K, 2) float32 frame-t px, radii (K,) float32 px, colors (K, 4) float32 straight RGBA;
    tail first, so the head is drawn on top.
    """
    duration = max(style.duration, 1.0)
    parts = [_sweep(section, t, duration, style, to_image, end=end)]
    if style.secondary > 0:
        rng = np.random.default_rng([int(seed) & 0x7FFFFFFF, 17])  # the same offsets every frame
        jitter = style.jitter_px
        for _ in range(style.secondary):
            off, dt = rng.uniform(-1.0, 1.0, 2)
            freq, phase = rng.uniform(0.5, 2.0), rng.uniform(0.0, 2 * np.pi)
            parts.insert(0, _sweep(section, t + 0.5 * jitter * dt, duration, style, to_image, offset=jitter * off,
                                   wobble=0.5 * jitter, weight=0.6, freq=freq, phase=phase, end=end))
    return tuple(np.concatenate([p[k] for p in parts]) for k in range(3))


def _sweep(section, t, duration: float, style: StreakStyle, to_image, *, offset: float = 0.0,
           wobble: float = 0.0, weight: float = 1.0, freq: float = 0.0, phase: float = 0.0, end=None):
    """One sweep of the streak's disc: the main streak, or a secondary copy ``offset`` px across
    the section with a ``wobble`` px sine of ``freq`` cycles per section and ``weight`` times the
    diameter and opacity."""
    empty = (np.zeros((0, 2), np.float32), np.zeros(0, np.float32), np.zeros((0, 4), np.float32))
    win = streak_window(section, t, duration, style.fade_out, end)
    fade = streak_fade(section, t, style.fade_in, style.fade_out, end)
    if win is None or style.opacity <= 0 or style.width_px <= 0 or fade <= 0:
        return empty
    s_lo, s_hi = (float(v) for v in section.g(np.array(win)))
    span = (s_hi - s_lo) * section.length
    if span <= 1e-6:
        return empty
    n = max(2, int(np.ceil(span / max(style.spacing_px, 0.25))) + 1)
    s = np.linspace(s_lo, s_hi, n)            # tail -> head
    pts = section.G(s)
    if offset or wobble:
        tang = np.gradient(pts, axis=0)
        norm = np.linalg.norm(tang, axis=1, keepdims=True)
        tang = np.divide(tang, norm, out=np.zeros_like(tang), where=norm > 1e-9)
        across = offset + wobble * np.sin(2 * np.pi * freq * s + phase)
        pts = pts + np.stack([-tang[:, 1], tang[:, 0]], 1) * across[:, None]
    age = np.clip((t - section.g_inv(s)) / duration, 0.0, 1.0)
    radii = 0.5 * weight * style.width_px * (1.0 - style.size_decay * age)   # a radius: half the width
    alpha = fade * weight * style.opacity * (1.0 - style.alpha_decay * age)
    rgb = np.broadcast_to(np.asarray(style.color, np.float32), (n, 3))
    return (apply(to_image, pts).astype(np.float32), radii.astype(np.float32),
            np.column_stack([rgb, alpha]).astype(np.float32))


@dataclass
class Polylines:
    """Packed polylines for :meth:`mcflow.render.layer.CueLayer.lines` (frame-t pixels)."""

    points: list = field(default_factory=list)
    colors: list = field(default_factory=list)
    widths: list = field(default_factory=list)
    closed: list = field(default_factory=list)

    def add(self, pts: np.ndarray, rgba: np.ndarray, width: float, closed: bool = False) -> None:
        if len(pts):
            self.points.append(np.asarray(pts, np.float32))
            self.colors.append(np.asarray(rgba, np.float32))
            self.widths.append(np.full(len(pts), width, np.float32))
            self.closed.append(bool(closed))

    def __len__(self) -> int:
        return len(self.points)

    def packed(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(points (N, 2), colors (N, 4), widths (N,), offsets (P + 1,), closed (P,))``."""
        if not self.points:
            return (np.zeros((0, 2), np.float32), np.zeros((0, 4), np.float32), np.zeros(0, np.float32),
                    np.zeros(1, np.int64), np.zeros(0, bool))
        offsets = np.concatenate([[0], np.cumsum([len(p) for p in self.points])]).astype(np.int64)
        return (np.concatenate(self.points), np.concatenate(self.colors), np.concatenate(self.widths),
                offsets, np.asarray(self.closed, bool))


def edge_runs(mask: np.ndarray) -> list[np.ndarray]:
    """Index runs of True in a cyclic boolean array (a closed boundary's samples), in order.

    A mask that is all True is one run starting at 0 (the caller closes it)."""
    mask = np.asarray(mask, bool)
    n = len(mask)
    if n == 0 or not mask.any():
        return []
    if mask.all():
        return [np.arange(n)]
    start = int(np.flatnonzero(~mask)[0])   # rotate so the cycle starts outside every run
    order = (np.arange(n) + start) % n
    m = mask[order]
    edges = np.flatnonzero(np.diff(np.concatenate([[0], m.astype(np.int8), [0]])))
    return [order[a:b] for a, b in zip(edges[::2], edges[1::2])]


def ghost_lines(edges, t: int, style: GhostStyle, duration: float, to_image: np.ndarray,
                out: Polylines) -> None:
    """Ghosting lines: the trailing edge at earlier frames along the streak.

    Parameters
    ----------
    edges : iterable of ``(tau, EdgeSample, weight)``
        The feature's boundary (:func:`mcflow.cues.trails.feature_edge`) at each frame ``tau < t``
        to ghost, compensated coordinates, and what the line's opacity is multiplied by (the fade
        of the streak it ghosts, :func:`streak_fade`).
    t : the frame drawn.
    style : the ``ghost`` section resolved at ``t``; a line ``a = t - tau`` frames old has opacity
        ``opacity (1 - decay a / duration)`` times, per vertex, the edge point's speed relative to
        the fastest point of that edge, eased from 0 at ``speed_threshold`` to 1 at the fastest,
        so only fast-moving parts are ghosted.
    duration : the streak's duration, frames.
    to_image : (3, 3) compensated -> frame-t pixels.
    out : the polylines to add to.
    """
    duration = max(float(duration), 1.0)
    thr = style.speed_threshold
    rgb = np.asarray(style.color, np.float32)
    for tau, edge, weight in edges:
        base = weight * style.opacity * (1.0 - style.decay * min((t - tau) / duration, 1.0))
        speed = np.linalg.norm(edge.motion, axis=1)
        top = float(speed.max()) if len(speed) else 0.0
        if base <= 0 or top <= 1e-9:
            continue
        rel = np.clip((speed / top - thr) / max(1.0 - thr, 1e-6), 0.0, 1.0)
        alpha = base * rel
        mask = edge.trailing & (alpha > 1e-3)
        pts = apply(to_image, edge.points)
        for run in edge_runs(mask):
            closed = len(run) == len(mask)
            cols = np.column_stack([np.broadcast_to(rgb, (len(run), 3)), alpha[run]])
            out.add(pts[run], cols, style.thickness_px, closed)


def echo_lines(contours, t: int, style: EchoStyle, to_image: np.ndarray, out: Polylines) -> None:
    """Futurist echoes: the whole feature's outline ghosted at earlier frames (Fig. 4 E, G).

    ``contours`` yields ``(k, contour)`` for k = 1..count, the feature's compensated contour
    ``k * echo.interval`` frames ago; echo k has opacity ``opacity (1 - decay (k - 1) / (count - 1))``.
    """
    count = max(style.count, 1)
    rgb = np.asarray(style.color, np.float32)
    for k, contour in contours:
        alpha = style.opacity * (1.0 - style.decay * (k - 1) / max(count - 1, 1))
        if alpha <= 0 or len(contour) < 2:
            continue
        pts = apply(to_image, np.asarray(contour, np.float64))
        cols = np.column_stack([np.broadcast_to(rgb, (len(pts), 3)), np.full(len(pts), alpha)])
        out.add(pts, cols, style.thickness_px, closed=True)


def ghost_times(t: int, start: float, interval: float) -> list[float]:
    """Times ``t - k interval`` (k >= 1) not before ``start``: where ghosting lines are drawn.
    ``interval`` may be a fraction of a frame (dense ghosting, motion blur); at most 512 times."""
    interval = max(float(interval), 1.0 / 64)
    kmax = min(int(np.floor((t - start) / interval + 1e-9)), 512)
    return [t - k * interval for k in range(1, kmax + 1)]


def ghost_times_along(path: np.ndarray, frames: np.ndarray, t: float, start: float, spacing: float) -> list[float]:
    """Times before ``t``, not before ``start``, at which the feature has come ``k spacing`` px
    (k >= 1) along its ``path`` to where it is at ``t``: ghosting lines sampled by distance, so
    fast motion gets as many lines per px as slow motion. ``path`` (N, 2) are the feature's
    (compensated) centroids at ``frames`` (N,), increasing, followed linearly between them (as
    edges are interpolated). At most 512 times; none where it does not move."""
    frames = np.asarray(frames, np.float64)
    path = np.asarray(path, np.float64).reshape(-1, 2)
    if len(frames) < 2 or spacing <= 0 or t <= start:
        return []
    lo, hi = max(float(start), float(frames[0])), min(float(t), float(frames[-1]))
    if hi <= lo:
        return []
    inside = (frames > lo) & (frames < hi)
    at = np.concatenate([[lo], frames[inside], [hi]])
    pts = np.stack([np.interp(at, frames, path[:, k]) for k in range(2)], 1)
    run = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    back = run[-1] - run                      # px still to go to the place at `hi`, falling with time
    n = min(int(np.floor(back[0] / spacing + 1e-9)), 512)
    if n <= 0:
        return []
    targets = spacing * np.arange(1, n + 1)
    # back is non-increasing in time: for each target the last sample still at least that far,
    # and the step after it, which crosses it (a pause, where back stays put, is never one)
    i = np.searchsorted(-back, -targets, side="right") - 1
    frac = (back[i] - targets) / (back[i] - back[i + 1])
    return [float(v) for v in at[i] + frac * (at[i + 1] - at[i])]
