"""Streak-line geometry: where the discs of a streak go at frame ``t`` (paper Sec. 4.1)."""

from __future__ import annotations

import numpy as np


def resample_polyline(points: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Points every ``spacing`` px along a polyline, and their arc-length fraction.

    Parameters
    ----------
    points : (N, 2) float array
        Polyline vertices in pixels, head first.
    spacing : float
        Distance between samples in pixels (> 0).

    Returns
    -------
    samples : (M, 2) float32
        Samples from the head (first vertex) towards the tail; M >= 1 when N >= 1.
    u : (M,) float32
        Arc-length fraction of each sample in [0, 1] (0 = head).
    """
    pts = np.asarray(points, np.float64)
    if len(pts) == 0:
        return np.zeros((0, 2), np.float32), np.zeros(0, np.float32)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    total = s[-1]
    if total <= 0:
        return pts[:1].astype(np.float32), np.zeros(1, np.float32)
    at = np.arange(0.0, total + 1e-9, max(spacing, 1e-3))
    x = np.interp(at, s, pts[:, 0])
    y = np.interp(at, s, pts[:, 1])
    return np.stack([x, y], 1).astype(np.float32), (at / total).astype(np.float32)


def streak_discs(path: np.ndarray, t: int, radius: float, style: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Discs of the streaks trailing a feature at frame ``t``.

    Three streaks are attached to the trailing edge (behind the centroid, at
    -0.6, 0 and +0.6 radii across the motion), swept back along the path
    from ``t`` to ``max(0, t - duration)``; discs shrink by ``size_decay`` and
    fade by ``alpha_decay`` from head to tail.

    Parameters
    ----------
    path : (T, 2) float array
        Feature centroid per frame, image pixels.
    t : int
        Frame index.
    radius : float
        Feature radius in pixels (where its trailing edge is).
    style : dict
        The ``streak`` style section resolved at ``t``.

    Returns
    -------
    centers (K, 2) float32, radii (K,) float32, colors (K, 4) float32 straight RGBA.
    """
    empty = (np.zeros((0, 2), np.float32), np.zeros(0, np.float32), np.zeros((0, 4), np.float32))
    path = np.asarray(path, np.float64)
    t = min(int(t), len(path) - 1)
    start = max(0, t - int(style["duration"]))
    if t - start < 1 or style["opacity"] <= 0 or style["width"] <= 0:
        return empty
    window = path[start: t + 1][::-1]  # head (now) first
    vel = window[0] - window[1]
    speed = float(np.linalg.norm(vel))
    if speed < 1e-6:
        return empty
    d = vel / speed
    normal = np.array([-d[1], d[0]])
    centers, radii, colors = [], [], []
    rgb = list(style["color"])[:3]
    for off in (-0.6, 0.0, 0.6):
        pts, u = resample_polyline(window - d * radius * 0.8 + normal * off * radius, float(style["spacing"]))
        rad = 0.5 * style["width"] * (1.0 - style["size_decay"] * u)
        alpha = style["opacity"] * (1.0 - style["alpha_decay"] * u)
        centers.append(pts)
        radii.append(rad.astype(np.float32))
        colors.append(np.column_stack([np.tile(rgb, (len(u), 1)), alpha]).astype(np.float32))
    # tail first, so the head is drawn on top
    return (np.concatenate(centers)[::-1].copy(), np.concatenate(radii)[::-1].copy(),
            np.concatenate(colors)[::-1].copy())
