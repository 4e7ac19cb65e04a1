"""Small constructors for cue-pipeline test data (straight and curved sections, rigid tracks)."""

from __future__ import annotations

import numpy as np

from mcflow.cues.model import Selection, SmoothSection
from mcflow.vision.tracks import FeatureTrack, TrackSet


def line_section(p0, p1, t0: int, t1: int, *, feature: str = "ball", trail: int = 0, k: int = 64) -> SmoothSection:
    """A straight section from ``p0`` at ``t0`` to ``p1`` at ``t1`` at constant speed."""
    p0, p1 = np.asarray(p0, np.float64), np.asarray(p1, np.float64)
    u = np.linspace(0.0, 1.0, k)[:, None]
    n = t1 - t0 + 1
    s = np.linspace(0.0, 1.0, n)
    return SmoothSection(feature=feature, trail=trail, kind="parabola", params=np.zeros(6), t0=t0, t1=t1,
                         points=p0 + (p1 - p0) * s[:, None], curve=p0 + (p1 - p0) * u, s=s,
                         curvature=np.zeros(n), hull_dist=np.zeros(n), residual=0.0)


def circle_track(path, radius: float = 10.0, *, name: str = "ball", n: int = 48, scale=None) -> FeatureTrack:
    """A circle of ``radius`` whose centre follows ``path`` (T, 2), compensated = image coordinates."""
    path = np.asarray(path, np.float64)
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    ref = path[0] + radius * np.stack([np.cos(a), np.sin(a)], 1)
    lcat = np.zeros((len(path), 4))
    lcat[:, 0] = 1.0 if scale is None else scale
    lcat[:, 2:] = path - path[0]
    # lcat_matrix is T(u, v) R S about the origin: keep the scale about the first centre
    if scale is not None:
        lcat[:, 2:] += path[0] - lcat[:, :1] * path[0]
    T = len(path)
    return FeatureTrack(name=name, frame=0, contour_ref=ref.astype(np.float32), lcat=lcat, confidence=np.ones(T),
                        error=np.zeros(T), occluded=np.zeros(T, bool))


def track_set(*features: FeatureTrack, width: int = 160, height: int = 120) -> TrackSet:
    T = len(features[0])
    return TrackSet(fps=30.0, width=width, height=height, homographies=np.tile(np.eye(3), (T, 1, 1)),
                    features={f.name: f for f in features})


def selection(*sections: SmoothSection, frames: int = 30) -> Selection:
    return Selection(frames=frames, sections=tuple(sections), index=tuple(range(len(sections))),
                     gains=tuple(1.0 for _ in sections))
