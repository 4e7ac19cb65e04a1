"""Every augmentation cue of one frame, grouped per feature in depth order (paper Sec. 4.1, 4.4)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..vision.lcat import apply, lcat_matrix
from ..vision.occlusion_buffer import OcclusionSet
from ..vision.tracks import FeatureTrack
from .model import Selection
from .options import CueStyle
from .streaks import (
    Polylines,
    echo_lines,
    ghost_lines,
    ghost_times,
    ghost_times_along,
    moving_along,
    streak_discs,
    streak_fade,
    streak_window,
)
from .trails import feature_edge


@dataclass
class FeatureCues:
    """One feature's cues at frame t, in frame-t pixels.

    ``discs`` is ``(centers (K, 2), radii (K,), colors (K, 4))``, ``lines`` the ghosting lines and
    echoes (drawn first, under the streaks); ``holes`` are the image contours at t of the features
    that stand in front of these cues (the feature itself and every feature at least as near);
    ``hidden`` is where the static world was seen in front of the feature's path (the occlusion
    buffer at t, (H, W) bool), or None; ``warp`` the feature's deformation at t (frame pixels ->
    frame pixels, :func:`mcflow.cues.deform.frame_mapping`) that its cues are deformed with, or None.
    """

    feature: str
    depth: int
    discs: tuple[np.ndarray, np.ndarray, np.ndarray]
    lines: Polylines = field(default_factory=Polylines)
    holes: list[np.ndarray] = field(default_factory=list)
    hidden: np.ndarray | None = None
    warp: object = None

    @property
    def empty(self) -> bool:
        return len(self.discs[0]) == 0 and len(self.lines) == 0


_KEPT: dict[int, tuple] = {}   # id(track) -> (weakref to it, {key: value}): see edge_at, _path
_KEPT_PER_TRACK = 512


def _kept(ft: FeatureTrack) -> dict:
    """What is kept for one track object while it lives (the same object: the track value is
    decoded once per process and its arrays are read-only), at most :data:`_KEPT_PER_TRACK` values."""
    import weakref

    got = _KEPT.get(id(ft))
    if got is None or got[0]() is not ft:
        for k in [k for k, (ref, _) in _KEPT.items() if ref() is None]:
            del _KEPT[k]
        got = _KEPT[id(ft)] = (weakref.ref(ft), {})
    return got[1]


def _keep(memo: dict, key, value):
    """Store ``value`` under ``key`` in a track's memo (the oldest entry gives way when it is full)."""
    if len(memo) >= _KEPT_PER_TRACK:
        del memo[next(iter(memo))]
    memo[key] = value
    return value


def _path(ft: FeatureTrack) -> np.ndarray:
    """(T, 2) the feature's compensated centroid at every frame, worked out once per track."""
    memo = _kept(ft)
    return memo["path"] if "path" in memo else _keep(memo, "path", ft.centroid_ref())


def edge_at(ft: FeatureTrack, tau: float, spacing: float = 3.0):
    """:func:`mcflow.cues.trails.feature_edge` at a possibly fractional frame ``tau``: between frames
    the LCAT is interpolated linearly (Sec. 4.1: ghosting lines are sampled "interpolating if
    required").

    A ghosting line drawn at frame ``t`` is drawn again at the frames after it while the streak
    lasts, so edges are kept per track object for as long as it lives (:func:`_kept`). Treat the
    result as read-only.
    """
    memo, key = _kept(ft), (float(tau), float(spacing))
    return memo[key] if key in memo else _keep(memo, key, _edge_at(ft, tau, spacing))


def _edge_at(ft: FeatureTrack, tau: float, spacing: float):
    if float(tau).is_integer():
        return feature_edge(ft, int(tau), spacing=spacing)
    at = np.clip([tau - 1.0, tau, tau + 1.0], 0.0, len(ft) - 1.0)
    rows = ft.lcat_at(at)
    lost = np.asarray(ft.lost, bool)
    near = lost[np.floor(at).astype(int)] | lost[np.ceil(at).astype(int)]   # lost on either side
    sub = replace(ft, lcat=rows, confidence=np.ones(3), error=np.zeros(3), occluded=np.zeros(3, bool), lost=near)
    return feature_edge(sub, 1, spacing=spacing)


def followed_until(sec, ft: FeatureTrack, t: int) -> int:
    """The last frame, up to ``t`` and the section's end, at which the feature's motion still
    follows ``sec`` at its head (:func:`mcflow.cues.streaks.moving_along`): a section that ends a
    frame or two after a bounce would otherwise draw its streak ahead of the feature; it ends
    (and fades) at its last frame before the turn instead."""
    last = len(ft) - 1
    k = min(int(t), int(sec.t1))
    while k > sec.t0:
        v = ft.centroid_at(min(k, last)) - ft.centroid_at(min(max(k - 1, 0), last))
        if moving_along(sec, k, v):
            return k
        k -= 1
    return k


def _ghosts(ft: FeatureTrack, t: int, spans: list, gh):
    """``(tau, edge, weight)`` of a feature's ghosting lines at frame ``t``: at ``gh.interval``
    frames apart, or ``gh.spacing_px`` px apart along its path, over its streaks' ``spans``
    ``[(from, to, fade)]``; a line takes the largest fade of the spans it lies in."""
    last = len(ft) - 1
    start = min(s[0] for s in spans)
    if gh.spacing_px > 0:
        frames = np.arange(max(int(np.floor(start)), 0), min(int(np.ceil(t)), last) + 1)
        taus = ghost_times_along(_path(ft)[frames], frames, t, start, gh.spacing_px)
    else:
        taus = ghost_times(t, start, gh.interval)
    for tau in taus:
        weight = max((f for lo, hi, f in spans if lo <= tau <= hi), default=0.0)
        if tau <= last and weight > 0:
            yield tau, edge_at(ft, tau), weight


def _echoes(ft: FeatureTrack, t: int, ec):
    """``(k, contour)`` of a feature's echoes at frame ``t``, k = 1..count: ``ec.interval`` frames
    apart, or, where ``ec.spacing`` is set, where the feature was ``k ec.spacing`` of its size (the
    square root of its area) back along its path (none where it has not come that far; between
    frames its outline is interpolated); frames where it was lost are skipped."""
    last = len(ft) - 1
    if ec.spacing > 0:
        import cv2

        now = min(int(t), last)
        size = float(np.sqrt(abs(cv2.contourArea(ft.contour(now).astype(np.float32)))))
        frames = np.arange(0, now + 1)
        back = ghost_times_along(_path(ft)[frames], frames, now, 0.0, ec.spacing * size)[: ec.count] if size > 0 else []
        return ((k, _contour_at(ft, tau)) for k, tau in enumerate(back, 1)
                if not (ft.lost[int(np.floor(tau))] or ft.lost[int(np.ceil(tau))]))
    step = max(ec.interval, 1)
    ts = [t - k * step for k in range(1, ec.count + 1) if t - k * step >= 0]
    return ((k, ft.contour(min(u, last))) for k, u in enumerate(ts, 1) if not ft.lost[min(u, last)])


def _contour_at(ft: FeatureTrack, tau: float) -> np.ndarray:
    """The feature's compensated contour at a possibly fractional frame ``tau`` (its LCAT
    interpolated linearly between frames, as :func:`edge_at` does)."""
    if float(tau).is_integer():
        return ft.contour(int(tau))
    return apply(lcat_matrix(*ft.lcat_at(tau)), ft.contour_ref).astype(np.float32)


def _deformed(contour: np.ndarray, warp) -> np.ndarray:
    """A feature's outline (frame pixels) as its deformation ``warp`` moves it (None: as it is)."""
    return contour if warp is None else np.asarray(warp(np.asarray(contour, np.float64)), np.float32)


def _behind(points: np.ndarray, last_two: np.ndarray) -> np.ndarray:
    """(N,) bool: points not ahead of ``last_two[1]`` (the centroid now) along the motion from
    ``last_two[0]`` (the centroid a frame ago)."""
    centre, v = last_two[1], last_two[1] - last_two[0]
    speed = float(np.linalg.norm(v))
    if speed < 0.5:
        return np.ones(len(points), bool)
    return (points - centre) @ (v / speed) <= 0.5


def frame_cues(select: Selection, tracks, t: int, style: CueStyle, opacity: float = 1.0, *,
               depth=None, occlusion: OcclusionSet | None = None, deform: dict | None = None) -> list[FeatureCues]:
    """The cues of frame ``t``, one group per feature with any, furthest feature first.

    Parameters
    ----------
    select : the chosen sections (:func:`mcflow.cues.hfilter.select_sections`).
    tracks : :class:`mcflow.vision.tracks.TrackSet` (LCATs, camera).
    t : frame index.
    style : the streak, ghost and echo sections resolved at ``t`` (:meth:`CueStyle.from_style`).
    opacity : multiplies every cue's opacity (0..1).
    depth : :class:`mcflow.depth.model.DepthOrder` (the ``depth`` node) or a ``{feature: code}``
        mapping, 0 = nearest; None: every feature at depth 0.
    occlusion : :class:`mcflow.vision.occlusion_buffer.OcclusionSet` (the ``occlusion`` node), or None:
        each feature's cues are hidden where its occlusion buffer holds an occluder at ``t``.
    deform : ``{feature: map}``, each feature's deformation at ``t`` (frame pixels -> frame pixels,
        :func:`mcflow.cues.deform.frame_mapping`; None or absent: not deformed), or None. A
        feature's cues are deformed with it, and hidden inside the deformed outlines.
    """
    deform = deform or {}
    t_img = min(int(t), tracks.frames - 1)
    to_image = np.linalg.inv(np.asarray(tracks.homographies[t_img], np.float64))
    st, gh, ec = style.streak, style.ghost, style.echo
    discs: dict[str, list] = {}
    spans: dict[str, list] = {}   # feature -> [(from, to, fade)]: the streaks' spans, for its ghosting lines
    # each feature's centroid at t - 1 and t (compensated): the motion its cues must trail
    moved = {name: np.stack([ft.centroid_at(min(max(t - 1, 0), len(ft) - 1)), ft.centroid_at(min(t, len(ft) - 1))])
             for name, ft in tracks.features.items()}
    for i, sec in zip(select.index, select.sections):
        if sec.feature not in tracks.features or not sec.t0 < t < sec.t1 + max(st.fade_out, 1.0):
            continue
        end = followed_until(sec, tracks.features[sec.feature], t)
        win = streak_window(sec, t, st.duration, st.fade_out, end)
        if win is None:
            continue
        pair = moved[sec.feature]
        live = t <= end   # else the streak of an ended section, fading where it was drawn last
        spans.setdefault(sec.feature, []).append((win[0], win[1], streak_fade(sec, t, st.fade_in, st.fade_out, end)))
        c, r, a = streak_discs(sec, t, st, to_image, seed=i, end=end)
        if live:
            # Cues trail the feature: at a sudden turn (a bounce) the head of a section can sit on
            # the feature's leading side for a frame; the discs there are dropped.
            keep = _behind(c, apply(to_image, pair))
            c, r, a = c[keep], r[keep], a[keep]
        discs.setdefault(sec.feature, []).append((c, r, a))
    depth = dict(getattr(depth, "codes", depth) or {})
    out = []
    for name, ft in tracks.features.items():
        lines = Polylines()
        last = len(ft) - 1
        if ft.lost[min(t, last)]:
            continue   # the tracker does not know where it is: nothing is drawn for it
        if ec.enabled:
            echo_lines(_echoes(ft, t, ec), t, ec, to_image, lines)
        if gh.enabled and name in spans:
            ghost_lines(_ghosts(ft, t, spans[name], gh), t, gh, st.duration, to_image, lines)
        parts = discs.get(name, [])
        d = (np.concatenate([p[0] for p in parts]) if parts else np.zeros((0, 2), np.float32),
             np.concatenate([p[1] for p in parts]) if parts else np.zeros(0, np.float32),
             np.concatenate([p[2] for p in parts]) if parts else np.zeros((0, 4), np.float32))
        if opacity != 1.0:
            d[2][:, 3] *= opacity
            for c in lines.colors:
                c[:, 3] *= opacity
        fc = FeatureCues(name, int(depth.get(name, 0)), d, lines, warp=deform.get(name))
        if fc.empty:
            continue
        mine = depth.get(name, 0)
        fc.holes = [_deformed(other.contour(min(t, len(other) - 1), tracks.homographies[t_img]), deform.get(oname))
                    for oname, other in tracks.features.items()
                    if depth.get(oname, 0) <= mine and not other.lost[min(t, len(other) - 1)]]
        if occlusion is not None:
            fc.hidden = occlusion.hidden(name, t_img)
        out.append(fc)
    out.sort(key=lambda fc: (-fc.depth, fc.feature))
    return out
