"""The data of the augmentation pipeline (paper Sec. 4.1): trails, smooth sections, the selection.

Every position here is in *compensated* coordinates (the pixel grid of the
camera reference frame, see :class:`mcflow.vision.tracks.TrackSet`), so a
streak stays where the feature was in the scene while the camera moves; the
renderer maps it into each frame with the inverse of that frame's homography.
Time is an integer frame index.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Trail:
    """A correspondence trail: one trailing-edge point of a feature followed from frame to frame.

    Attributes
    ----------
    feature : str
        Name of the tracked feature the trail belongs to.
    t0 : int
        Frame of ``points[0]``; point ``i`` is at frame ``t0 + i``.
    points : (n, 2) float64
        Positions, compensated pixels, one per frame (n >= 2).
    curvature : (n,) float64
        Absolute curvature of the feature's boundary at each point, 1/px.
    hull_dist : (n,) float64
        Distance of each point from the convex hull of the feature's contour at its frame, px (>= 0).
    """

    feature: str
    t0: int
    points: np.ndarray
    curvature: np.ndarray
    hull_dist: np.ndarray

    @property
    def t1(self) -> int:
        """Frame of the last point (inclusive)."""
        return self.t0 + len(self.points) - 1


@dataclass(frozen=True)
class TrailSet:
    """Every correspondence trail of a clip (output of the ``trails`` node)."""

    frames: int
    trails: tuple[Trail, ...]


@dataclass(frozen=True)
class SmoothSection:
    """A stretch of one trail modelled by one conic fragment (ellipse, or parabola with lines as its
    degenerate case), with the paper's ``G(s)``, ``g(t)`` and ``g'(s)``.

    Attributes
    ----------
    feature : str
        Feature the trail belongs to.
    trail : int
        Index of the trail in its :class:`TrailSet`.
    kind : str
        ``"ellipse"`` or ``"parabola"``.
    params : (k,) float64
        The fitted curve. Ellipse: ``(cx, cy, a, b, phi)`` (centre px, semi-axes px, rotation rad).
        Parabola: ``(ox, oy, phi, c0, c1, c2)``: in the frame rotated by ``phi`` about ``(ox, oy)``
        the curve is ``y' = c0 + c1 x' + c2 x'^2``.
    t0, t1 : int
        ``g'(0)`` and ``g'(1)``: first and last frame of the section (inclusive, t1 > t0).
    points : (n, 2) float64
        The trail's data points over ``t0..t1`` (n = t1 - t0 + 1), compensated px.
    curve : (K, 2) float64
        ``G(s)`` tabulated at ``s = linspace(0, 1, K)``: the fitted curve from the point nearest the
        first data point to the point nearest the last one, evenly spaced by arc length.
    s : (n,) float64
        ``g(t)`` for ``t = t0..t1``: non-decreasing, ``s[0] = 0``, ``s[-1] = 1``.
    curvature, hull_dist : (n,) float64
        The trail's attributes at the data points (see :class:`Trail`).
    residual : float
        RMS distance of the data points from the fitted curve, px.
    """

    feature: str
    trail: int
    kind: str
    params: np.ndarray
    t0: int
    t1: int
    points: np.ndarray
    curve: np.ndarray
    s: np.ndarray
    curvature: np.ndarray
    hull_dist: np.ndarray
    residual: float

    @property
    def duration(self) -> int:
        """``g'(1) - g'(0)`` in frames."""
        return self.t1 - self.t0

    @property
    def length(self) -> float:
        """``L(x)``: arc length of the fitted curve, px."""
        return float(np.linalg.norm(np.diff(self.curve, axis=0), axis=1).sum())

    @property
    def speed(self) -> float:
        """``v(x) = L(x) / t(x)``: mean speed, px per frame."""
        return self.length / max(self.duration, 1)

    def G(self, s) -> np.ndarray:
        """Points of the curve at arc-length parameters ``s`` in [0, 1] (clamped): (m, 2) float64."""
        s = np.clip(np.atleast_1d(np.asarray(s, np.float64)), 0.0, 1.0)
        u = np.linspace(0.0, 1.0, len(self.curve))
        return np.stack([np.interp(s, u, self.curve[:, 0]), np.interp(s, u, self.curve[:, 1])], 1)

    def g(self, t) -> np.ndarray:
        """Arc-length parameter at (fractional) frames ``t``, clamped to the section's duration."""
        return np.interp(np.asarray(t, np.float64), np.arange(self.t0, self.t1 + 1, dtype=np.float64), self.s)

    def g_inv(self, s) -> np.ndarray:
        """``g'(s)``: the (fractional) frame at which the section reaches ``s`` (first such frame where
        ``g`` is flat)."""
        s = np.clip(np.asarray(s, np.float64), 0.0, 1.0)
        ts = np.arange(self.t0, self.t1 + 1, dtype=np.float64)
        # np.interp needs strictly increasing x: keep the first frame of each flat run
        keep = np.concatenate([[True], np.diff(self.s) > 1e-12])
        return np.interp(s, self.s[keep], ts[keep])


@dataclass(frozen=True)
class SectionSet:
    """Every smooth section of a clip's trails (output of the ``sections`` node)."""

    frames: int
    sections: tuple[SmoothSection, ...]


@dataclass(frozen=True)
class Selection:
    """The sections chosen by the H-filter (Eq. 3), in the order they were added.

    ``sections[i]`` was added with gain ``gains[i]`` (the bracket of Eq. 3 at that step);
    ``index[i]`` is its position in the input :class:`SectionSet`.
    """

    frames: int
    sections: tuple[SmoothSection, ...]
    index: tuple[int, ...]
    gains: tuple[float, ...]
