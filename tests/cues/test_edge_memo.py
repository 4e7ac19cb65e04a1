"""edge_at keeps the edges it worked out per track object: the same values as working them out again,
never another track's."""

from __future__ import annotations

import gc

import numpy as np

from mcflow.cues.frame import edge_at
from mcflow.cues.trails import feature_edge

from tests.cues.builders import circle_track


def path(n, vx):
    return np.stack([20 + vx * np.arange(n), 40 + 0.5 * np.arange(n)], 1).astype(float)


def same(a, b):
    return all(np.array_equal(getattr(a, f), getattr(b, f)) for f in ("points", "normals", "motion", "trailing"))


def test_kept_edges_equal_fresh_ones_at_whole_and_fractional_frames():
    ft = circle_track(path(20, 3.0))
    for tau in (5, 5.5, 5, 12.25, 12.25):
        got = edge_at(ft, tau)
        assert got is edge_at(ft, tau)
        if float(tau).is_integer():
            assert same(got, feature_edge(ft, int(tau), spacing=3.0))


def test_another_track_never_gets_a_kept_edge():
    fast = edge_at(circle_track(path(20, 6.0)), 8)
    gc.collect()   # the first track is gone: its id may be reused by the next
    slow_track = circle_track(path(20, 1.0))
    slow = edge_at(slow_track, 8)
    assert same(slow, feature_edge(slow_track, 8, spacing=3.0))
    assert not np.allclose(np.linalg.norm(fast.motion, axis=1).max(), np.linalg.norm(slow.motion, axis=1).max())
