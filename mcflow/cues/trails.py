"""Correspondence trails over a feature's trailing edge (paper Sec. 4.1).

The boundary of each feature is sampled every ``spacing`` px at every frame; a
sample is on the *trailing edge* when its motion vector points against the
outward normal. Trailing edges of consecutive frames are put in
correspondence not with the per-point LCAT (that would give point
trajectories, which are not streak lines) but with a transform built from the
feature's centroid: rotate the centroid's motion direction at t onto the one
at t+1, scale by the ratio of the LCAT scales, translate by the centroid's
displacement; each transformed point is linked to its nearest trailing sample
at t+1. Chained links are the trails.

Everything is in compensated coordinates (see :class:`mcflow.vision.tracks.TrackSet`).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.spatial import cKDTree

from mcflow.vision.tracks import FeatureTrack, TrackSet, polygon_centroid

from .model import Trail, TrailSet
from .speed import followed_velocity

# a link may land this many sample spacings from the transformed point before it is refused
_LINK_REACH = 3.0
# the centroid's velocity is measured over a chord of at least this many sample spacings (see
# speed.chord_velocity): its direction anchors the samples and turns the link transform, so its
# noise would slide every sample along the contour and make the trails jitter along themselves
_VEL_REACH = 2.0
_VEL_FRAMES = 8  # ... over at most this many frames either side


@dataclass(frozen=True)
class EdgeSample:
    """One feature's boundary at one frame, compensated coordinates.

    Attributes
    ----------
    points : (N, 2) float64
        Boundary samples, px, evenly spaced by arc length along the contour.
    normals : (N, 2) float64
        Unit outward normals.
    curvature : (N,) float64
        Absolute boundary curvature, 1/px.
    motion : (N, 2) float64
        Motion vector of each sample from the LCATs, px/frame.
    trailing : (N,) bool
        ``dot(motion, normal) < 0`` and ``|motion| > min_speed``.
    hull_dist : (N,) float64
        Distance of each sample from the convex hull of the contour, px (0 on the hull).
    """

    points: np.ndarray
    normals: np.ndarray
    curvature: np.ndarray
    motion: np.ndarray
    trailing: np.ndarray
    hull_dist: np.ndarray


def boundary_samples(contour, spacing: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sample a closed contour evenly by arc length.

    Parameters
    ----------
    contour : (M, 2) array-like
        Vertices of a simple closed polygon, px, either orientation (the last vertex joins the first).
    spacing : float
        Wanted distance between samples along the contour, px (> 0). The actual spacing is
        ``perimeter / n`` with ``n = max(3, round(perimeter / spacing))``.

    Returns
    -------
    points : (n, 2) float64
        Samples, px, starting at the contour's first vertex and following its order.
    normals : (n, 2) float64
        Unit outward normals (from the central-difference tangent).
    curvature : (n,) float64
        Absolute curvature, 1/px: the turning angle between the chords to the samples two steps
        behind and ahead, over the arc length between the chords' midpoints.
        All three are empty when the contour has no length.
    """
    p = np.asarray(contour, np.float64).reshape(-1, 2)
    if len(p) < 2:
        return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0)
    closed = np.concatenate([p, p[:1]])
    seg = np.hypot(*np.diff(closed, axis=0).T)
    keep = seg > 1e-12
    if not keep.all():  # repeated vertices would give flat steps in the arc-length table
        p = p[keep]
        closed = np.concatenate([p, p[:1]])
        seg = seg[keep]
    perim = float(seg.sum())
    if len(p) < 2 or perim <= 1e-9:
        return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0)
    n = max(3, round(perim / max(spacing, 1e-6)))
    ds = perim / n
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    at = np.arange(n) * ds
    pts = np.stack([np.interp(at, cum, closed[:, 0]), np.interp(at, cum, closed[:, 1])], 1)

    tan = _shift(pts, -1) - _shift(pts, 1)
    x, y = closed[:, 0], closed[:, 1]
    # (t_y, -t_x) is outward for a positive shoelace area, whatever way the y axis points
    sign = 1.0 if float(x[:-1] @ y[1:] - x[1:] @ y[:-1]) >= 0 else -1.0
    normals = np.stack([tan[:, 1], -tan[:, 0]], 1) * (sign / np.maximum(np.hypot(*tan.T), 1e-12))[:, None]

    k = 2 if n >= 8 else 1
    d1 = pts - _shift(pts, k)
    d2 = _shift(pts, -k) - pts
    turn = np.arctan2(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0], d1[:, 0] * d2[:, 0] + d1[:, 1] * d2[:, 1])
    return pts, normals, np.abs(turn) / (k * ds)


def _shift(a: np.ndarray, k: int) -> np.ndarray:
    """``np.roll(a, k, axis=0)`` without its overhead (this runs per frame)."""
    return np.concatenate([a[-k:], a[:-k]])


def _hull_index(poly: np.ndarray) -> np.ndarray:
    """Indices of the convex-hull vertices of ``poly`` (M, 2), in hull order."""
    if len(poly) == 0:
        return np.zeros(0, np.int64)
    return cv2.convexHull(np.asarray(poly, np.float32), returnPoints=False).ravel().astype(np.int64)


def _hull_dist(poly: np.ndarray, pts: np.ndarray, hull: np.ndarray) -> np.ndarray:
    """(n,) distance of ``pts`` (n, 2) inside ``poly`` (M, 2) from the boundary of its convex hull,
    whose vertex indices are ``hull``."""
    if len(pts) == 0:
        return np.zeros(0)
    h = poly[hull]
    e = _shift(h, -1) - h
    length = np.hypot(*e.T)
    ok = length > 1e-9
    if ok.sum() < 3:  # a degenerate (flat) hull: every sample lies on it
        return np.zeros(len(pts))
    h, e, length = h[ok], e[ok], length[ok]
    sign = 1.0 if float(h[:, 0] @ e[:, 1] - h[:, 1] @ e[:, 0]) >= 0 else -1.0
    out = np.stack([e[:, 1], -e[:, 0]], 1) * (sign / length)[:, None]
    # inside a convex polygon the distance to its boundary is the least distance to an edge's line
    d = ((h * out).sum(1) - pts @ out.T).min(axis=1)
    return np.where(d < 1e-9, 0.0, d)


def _matrices(lcat: np.ndarray) -> np.ndarray:
    """(T, 3, 3) LCAT matrices (:func:`mcflow.vision.lcat.lcat_matrix`) of a (T, 4) parameter array."""
    p = np.asarray(lcat, np.float64).reshape(-1, 4)
    c, sn = np.cos(p[:, 1]) * p[:, 0], np.sin(p[:, 1]) * p[:, 0]
    out = np.zeros((len(p), 3, 3))
    out[:, 0, 0], out[:, 0, 1], out[:, 0, 2] = c, -sn, p[:, 2]
    out[:, 1, 0], out[:, 1, 1], out[:, 1, 2] = sn, c, p[:, 3]
    out[:, 2, 2] = 1.0
    return out


def _motion_matrices(mats: np.ndarray) -> np.ndarray:
    """(T, 2, 3) affine maps from a frame-t compensated point to its velocity, px/frame.

    Central difference of ``M_{t+1} M_t^-1`` and ``M_{t-1} M_t^-1``; one-sided at the clip's
    ends; zero for a one-frame clip.
    """
    n = len(mats)
    out = np.zeros((n, 2, 3))
    if n < 2:
        return out
    inv = np.linalg.inv(mats)
    fwd = mats[1:] @ inv[:-1]  # t -> t+1, for t = 0..T-2
    bwd = mats[:-1] @ inv[1:]  # t -> t-1, for t = 1..T-1
    eye = np.eye(3)
    out[0] = (fwd[0] - eye)[:2]
    out[-1] = (eye - bwd[-1])[:2]
    out[1:-1] = ((fwd[1:] - bwd[:-1]) / 2.0)[:, :2]
    return out


def _start_behind(contour: np.ndarray, origin: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """``contour`` re-started where the ray from ``origin`` along ``direction`` leaves it (the outermost
    crossing; the vertex furthest along ``direction`` if the ray misses)."""
    e = _shift(contour, -1) - contour
    w = contour - origin
    den = direction[0] * e[:, 1] - direction[1] * e[:, 0]
    ok = np.abs(den) > 1e-12
    safe = np.where(ok, den, 1.0)
    lam = (w[:, 0] * e[:, 1] - w[:, 1] * e[:, 0]) / safe
    tau = (w[:, 0] * direction[1] - w[:, 1] * direction[0]) / safe
    hit = ok & (lam > 0) & (tau >= 0) & (tau < 1)
    if hit.any():
        i = int(np.flatnonzero(hit)[np.argmax(lam[hit])])
        start = contour[i] + tau[i] * e[i]
    else:
        i = int(np.argmax(contour @ direction))
        start = contour[i]
    return np.concatenate([start[None], contour[i + 1:], contour[:i + 1]])


def _edge(contour: np.ndarray, hull: np.ndarray, motion_map: np.ndarray, centroid: np.ndarray,
          spacing: float, min_speed: float, vel: np.ndarray | None = None) -> EdgeSample:
    if vel is None:
        vel = motion_map[:, :2] @ centroid + motion_map[:, 2]
    # Sampling from the contour's first vertex would make the samples spin with the feature and
    # nearest-neighbour links would then follow them (point trajectories); starting from the point
    # behind the centroid ties the samples to the motion direction, as the link transform is.
    start = _start_behind(contour, centroid, -vel) if len(contour) and np.hypot(*vel) > 1e-9 else contour
    pts, normals, curv = boundary_samples(start, spacing)
    motion = pts @ motion_map[:, :2].T + motion_map[:, 2]
    speed = np.linalg.norm(motion, axis=1)
    trailing = ((motion * normals).sum(1) < 0.0) & (speed > min_speed)
    return EdgeSample(pts, normals, curv, motion, trailing, _hull_dist(contour, pts, hull))


def feature_edge(ft: FeatureTrack, t: int, *, spacing: float = 4.0, min_speed: float = 0.25) -> EdgeSample:
    """The sampled boundary of a feature at frame ``t`` with its trailing edge.

    The samples start where the ray from the centroid against its motion leaves the contour
    (at the contour's first vertex when the centroid is at rest) and follow the contour's order;
    the centroid's motion is measured as the trails measure it (over a chord of at least two
    sample spacings, :func:`mcflow.cues.speed.chord_velocity`), so these are the samples the
    trails link.

    Parameters
    ----------
    ft : FeatureTrack
        The tracked feature; its LCAT gives both the contour at ``t`` and the motion.
    t : int
        Frame index, ``0 <= t < len(ft)``. Occluded frames use the interpolated LCAT as is.
    spacing : float
        Sample spacing along the boundary, px.
    min_speed : float
        Samples moving at most this fast (px/frame) are never trailing.

    Returns
    -------
    EdgeSample
        Compensated coordinates of frame ``t``.
    """
    lo = max(t - _VEL_FRAMES, 0)
    mats = _matrices(ft.lcat[lo: t + _VEL_FRAMES + 1])
    m = mats[t - lo]
    local = _motion_matrices(mats[max(t - lo - 1, 0): t - lo + 2])[min(t - lo, 1)]
    contour = _contour(ft, m)
    c_ref = polygon_centroid(np.asarray(ft.contour_ref, np.float64))
    mu = mats[:, :2, :2] @ c_ref + mats[:, :2, 2]
    vel = followed_velocity(mu, ft.lost[lo: t + _VEL_FRAMES + 1], _VEL_REACH * spacing, most=_VEL_FRAMES)[t - lo]
    return _edge(contour, _hull_index(contour), local, mu[t - lo], spacing, min_speed, vel)


def _contour(ft: FeatureTrack, m: np.ndarray) -> np.ndarray:
    ref = np.asarray(ft.contour_ref, np.float64).reshape(-1, 2)
    return ref @ m[:2, :2].T + m[:2, 2]


def correspondence_trails(ft: FeatureTrack, *, spacing: float = 4.0, min_speed: float = 0.5,
                          min_length: int = 3) -> list[Trail]:
    """Correspondence trails over the trailing edge of one feature.

    At each frame t the trailing samples are mapped to t+1 by
    ``q = mu_{t+1} + (s_{t+1} / s_t) R(phi) (p - mu_t)``, with ``mu`` the centroid, ``s`` the
    LCAT scale and ``phi`` the angle from the centroid's motion direction at t to the one at t+1
    (the centroid's velocity measured over a chord of at least ``2 * spacing`` px and at most 8
    frames either side, so that its noise does not slide the samples along the contour);
    ``q`` links ``p`` to its nearest trailing sample at t+1 if that is within ``3 * spacing``.
    Where several trails reach one sample, the one whose ``q`` is closest continues and the
    others end; trailing samples nobody reached start new trails. No trailing edge exists at
    frames where the centroid moves slower than ``min_speed``.

    Parameters
    ----------
    ft : FeatureTrack
        The tracked feature (compensated coordinates; occluded frames use the interpolated LCAT).
    spacing : float
        Boundary sample spacing, px.
    min_speed : float
        Centroid speed (px/frame) below which the feature has no trailing edge; also the
        per-sample speed a trailing sample must exceed.
    min_length : int
        Trails with fewer points are dropped (at least 2 points are always required).

    Returns
    -------
    list of Trail
        Sorted by ``(t0, points[0, 0], points[0, 1])``; empty for a feature at rest.
    """
    n_frames = len(ft)
    if n_frames < 2 or len(ft.contour_ref) < 3:
        return []
    mats = _matrices(ft.lcat)
    motion_maps = _motion_matrices(mats)
    c_ref = polygon_centroid(np.asarray(ft.contour_ref, np.float64))
    mu = mats[:, :2, :2] @ c_ref + mats[:, :2, 2]
    vel = followed_velocity(mu, ft.lost, _VEL_REACH * spacing, most=_VEL_FRAMES)
    moving = (np.linalg.norm(vel, axis=1) >= min_speed) & ~ft.lost   # no edge where the feature is lost
    scale = np.asarray(ft.lcat[:, 0], np.float64)
    # a similarity keeps the hull's vertices: find them once
    hull = _hull_index(ft.contour_ref)

    rows = []  # per frame: trail id, frame, point, curvature, hull distance of each trailing sample
    prev_pts = prev_ids = None
    next_id = 0
    for t in range(n_frames):
        if not moving[t]:
            prev_pts = None
            continue
        e = _edge(_contour(ft, mats[t]), hull, motion_maps[t], mu[t], spacing, min_speed, vel[t])
        tr = np.flatnonzero(e.trailing)
        if len(tr) == 0:
            prev_pts = None
            continue
        pts = e.points[tr]
        ids = np.full(len(tr), -1, np.int64)
        if prev_pts is not None:
            v0, v1 = vel[t - 1], vel[t]
            phi = np.arctan2(v0[0] * v1[1] - v0[1] * v1[0], v0 @ v1)
            rot = (scale[t] / scale[t - 1]) * np.array([[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]])
            q = mu[t] + (prev_pts - mu[t - 1]) @ rot.T
            d, j = cKDTree(pts).query(q, distance_upper_bound=_LINK_REACH * spacing)
            src = np.flatnonzero(np.isfinite(d))
            if len(src):
                order = np.lexsort((d[src], j[src]))  # by target, then by distance
                src, tgt = src[order], j[src][order]
                _, first = np.unique(tgt, return_index=True)
                ids[tgt[first]] = prev_ids[src[first]]
        fresh = ids < 0
        ids[fresh] = next_id + np.arange(int(fresh.sum()))
        next_id += int(fresh.sum())
        rows.append((ids, np.full(len(tr), t), pts, e.curvature[tr], e.hull_dist[tr]))
        prev_pts, prev_ids = pts, ids
    if not rows:
        return []

    ids, ts, pts, curv, hull = (np.concatenate(col) for col in zip(*rows))
    order = np.lexsort((ts, ids))
    ids, ts, pts, curv, hull = ids[order], ts[order], pts[order], curv[order], hull[order]
    _, start, count = np.unique(ids, return_index=True, return_counts=True)
    need = max(int(min_length), 2)
    trails = [Trail(ft.name, int(ts[a]), pts[a:a + c].copy(), curv[a:a + c].copy(), hull[a:a + c].copy())
              for a, c in zip(start, count) if c >= need]
    trails.sort(key=lambda tr: (tr.t0, float(tr.points[0, 0]), float(tr.points[0, 1])))
    return trails


def clip_trails(tracks: TrackSet, *, spacing: float = 4.0, min_speed: float = 0.5,
                min_length: int = 3) -> TrailSet:
    """Correspondence trails of every feature of a clip (the ``trails`` node).

    Parameters
    ----------
    tracks : TrackSet
        The tracked features; trails are in its compensated coordinates.
    spacing, min_speed, min_length
        As in :func:`correspondence_trails`.

    Returns
    -------
    TrailSet
        All trails, sorted by ``(t0, points[0, 0], points[0, 1], feature)``.
    """
    trails = [tr for name in sorted(tracks.features)
              for tr in correspondence_trails(tracks.features[name], spacing=spacing,
                                              min_speed=min_speed, min_length=min_length)]
    trails.sort(key=lambda tr: (tr.t0, float(tr.points[0, 0]), float(tr.points[0, 1]), tr.feature))
    return TrailSet(frames=tracks.frames, trails=tuple(trails))
