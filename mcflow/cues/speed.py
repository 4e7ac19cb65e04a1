"""Speed of a tracked point measured over a chord long enough that the tracking noise cannot fake
or hide motion (used by the trails' link transform and the sections' slowness test)."""

from __future__ import annotations

import numpy as np


def chord_velocity(points: np.ndarray, reach: float, *, least: int = 1, most: int = 8) -> np.ndarray:
    """(T, 2) velocity of a point sampled once a frame, px/frame.

    At frame ``t`` it is the chord ``points[t+h] - points[t-h]`` over its frames (one-sided at the
    ends), ``h`` the least of ``least``..``most`` whose chord is at least ``reach`` px long (``most``
    when none is). A point that wobbles by ``e`` px moves its one-frame velocity by about ``e``
    px/frame, which at 1 px/frame turns its direction by ``e`` rad and can make it look stopped; a
    chord of ``reach`` px bounds the error to about ``e / reach`` whatever the speed, and fast motion
    keeps the short chord, so its turns and stops stay sharp. Zeros for fewer than two points.

    Parameters
    ----------
    points : (T, 2) float array
        Positions, px, one per frame.
    reach : float
        Shortest chord, px.
    least, most : int
        Fewest and most frames either side (``1 <= least <= most``).
    """
    p = np.asarray(points, np.float64).reshape(-1, 2)
    n = len(p)
    if n < 2:
        return np.zeros((n, 2))
    least = max(int(least), 1)
    most = max(int(most), least)
    k = np.arange(n)
    vel = np.zeros((n, 2))
    todo = np.ones(n, bool)
    for h in range(least, most + 1):
        lo, hi = np.maximum(k - h, 0), np.minimum(k + h, n - 1)
        chord = p[hi] - p[lo]
        # at h >= n - 1 every chord spans the whole input: a longer h changes nothing
        take = todo & ((np.hypot(chord[:, 0], chord[:, 1]) >= reach) | (h == most) | (h >= n - 1))
        vel[take] = chord[take] / (hi - lo)[take, None]
        todo &= ~take
        if not todo.any():
            break
    return vel


def followed_velocity(points: np.ndarray, lost: np.ndarray, reach: float, **kw) -> np.ndarray:
    """:func:`chord_velocity` over each run of frames where the feature is followed (not ``lost``),
    so no chord spans a gap in which the tracker did not know where it was; zeros where lost."""
    p = np.asarray(points, np.float64).reshape(-1, 2)
    ok = ~np.asarray(lost, bool)
    vel = np.zeros((len(p), 2))
    edges = np.flatnonzero(np.diff(np.concatenate([[0], ok.astype(np.int8), [0]])))
    for a, b in zip(edges[::2], edges[1::2]):
        vel[a:b] = chord_velocity(p[a:b], reach, **kw)
    return vel
