"""Streak, ghost and echo geometry of one frame (paper Sec. 4.1), on constructed sections and tracks."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mcflow.depth.model import DepthOrder
from mcflow.cues.frame import frame_cues
from mcflow.cues.options import CueStyle, StreakStyle
from mcflow.cues.streaks import (
    Polylines,
    edge_runs,
    ghost_times,
    streak_discs,
    streak_window,
)

from .builders import circle_track, line_section, selection, track_set

STREAK = {"width": 6.0, "duration": 10, "color": [1.0, 0.5, 0.0], "opacity": 0.8, "size_decay": 0.5,
          "alpha_decay": 0.75, "spacing": 1.0, "secondary": 0, "jitter": 0.0,
          "fade_in": 0.0, "fade_out": 0.0}
GHOST = {"enabled": True, "interval": 2, "spacing_px": 0.0, "thickness": 2.0, "opacity": 0.6, "decay": 0.5,
         "speed_threshold": 0.5,
         "color": [1.0, 1.0, 1.0]}
ECHO = {"enabled": False, "count": 3, "interval": 4, "spacing": 0.0, "opacity": 0.5, "decay": 0.5, "thickness": 2.0,
        "color": [1.0, 1.0, 1.0]}
I3 = np.eye(3)


def test_window_follows_the_section_and_clamps():
    sec = line_section((0, 0), (100, 0), 10, 30)
    assert streak_window(sec, 5, 10) is None
    assert streak_window(sec, 10, 10) is None          # the section has only just begun
    assert streak_window(sec, 15, 10) == (10.0, 15.0)
    assert streak_window(sec, 25, 10) == (15.0, 25.0)
    assert streak_window(sec, 30, 10) == (20.0, 30.0)
    assert streak_window(sec, 31, 10) is None          # the curve exists only over its duration


def test_streak_runs_from_now_back_delta_frames_with_decays():
    sec = line_section((0, 50), (200, 50), 0, 20)      # 10 px per frame
    c, r, a = streak_discs(sec, 15, StreakStyle.from_section(STREAK), I3)
    # tail first: from G(g(5)) = x 50 to G(g(15)) = x 150, every spacing px
    assert c[0] == pytest.approx([50, 50], abs=1e-4) and c[-1] == pytest.approx([150, 50], abs=1e-4)
    assert np.diff(c[:, 0]).max() <= 1.0 + 1e-6
    age = (150 - c[:, 0]) / 10.0 / 10.0                 # frames ago / Delta
    np.testing.assert_allclose(r, 3.0 * (1 - 0.5 * age), atol=1e-5)
    np.testing.assert_allclose(a[:, 3], 0.8 * (1 - 0.75 * age), atol=1e-5)
    np.testing.assert_allclose(a[:, :3], np.tile([1.0, 0.5, 0.0], (len(a), 1)))


def test_streak_never_starts_before_the_section():
    sec = line_section((0, 0), (60, 0), 10, 16)
    c, _, _ = streak_discs(sec, 13, StreakStyle.from_section(STREAK), I3)
    assert c[:, 0].min() == pytest.approx(0.0, abs=1e-4)   # max(g'(0), t - Delta) = 10
    assert c[:, 0].max() == pytest.approx(30.0, abs=1e-4)


def test_streak_is_mapped_into_the_frame():
    sec = line_section((0, 0), (100, 0), 0, 10)
    to_img = np.array([[1, 0, 5], [0, 1, -7], [0, 0, 1]], float)
    c0, _, _ = streak_discs(sec, 8, StreakStyle.from_section(STREAK), I3)
    c1, _, _ = streak_discs(sec, 8, StreakStyle.from_section(STREAK), to_img)
    np.testing.assert_allclose(c1 - c0, np.tile([5, -7], (len(c0), 1)), atol=1e-4)


def test_hidden_when_transparent_or_thin():
    sec = line_section((0, 0), (100, 0), 0, 10)
    assert len(streak_discs(sec, 5, StreakStyle.from_section({**STREAK, "opacity": 0.0}), I3)[0]) == 0
    assert len(streak_discs(sec, 5, StreakStyle.from_section({**STREAK, "width": 0.0}), I3)[0]) == 0


def test_secondary_streaks_are_offset_fainter_and_steady():
    sec = line_section((0, 50), (200, 50), 0, 20)
    style = StreakStyle.from_section({**STREAK, "secondary": 2, "jitter": 3.0})
    c, r, a = streak_discs(sec, 15, style, I3, seed=4)
    main, _, _ = streak_discs(sec, 15, StreakStyle.from_section(STREAK), I3)
    extra = len(c) - len(main)
    assert extra > 0
    off = np.abs(c[:extra, 1] - 50)
    assert off.max() <= 3.0 * 1.5 + 1e-6 and off.max() > 0.1
    assert a[:extra, 3].max() <= 0.6 * 0.8 + 1e-6
    again = streak_discs(sec, 15, style, I3, seed=4)
    np.testing.assert_array_equal(c, again[0])


@given(st.lists(st.booleans(), min_size=1, max_size=40))
@settings(max_examples=100, deadline=None)
def test_edge_runs_partition_the_true_samples(mask):
    mask = np.array(mask)
    runs = edge_runs(mask)
    got = np.concatenate(runs) if runs else np.zeros(0, int)
    assert sorted(got.tolist()) == np.flatnonzero(mask).tolist()
    for run in runs:   # each run is consecutive around the cycle
        assert np.all((np.diff(run) % len(mask)) == 1)
    if 0 < mask.sum() < len(mask):
        assert len(runs) == int(np.sum(mask & ~np.roll(mask, 1)))


def test_ghost_times():
    assert ghost_times(20, 10, 3) == [17, 14, 11]
    assert ghost_times(20, 20, 3) == []
    assert ghost_times(20, 14, 1) == [19, 18, 17, 16, 15, 14]


def _moving_ball(T=30, speed=4.0):
    path = np.stack([20 + speed * np.arange(T), np.full(T, 60.0)], 1)
    return circle_track(path, 10.0), path


def test_frame_cues_trail_the_ball_and_ghost_its_back():
    ft, path = _moving_ball()
    tracks = track_set(ft)
    sec = line_section(path[2] - (10, 0), path[25] - (10, 0), 2, 25)   # the trailing point's path
    style = CueStyle.from_style({"streak": STREAK, "ghost": GHOST, "echo": ECHO})
    (fc,) = frame_cues(selection(sec), tracks, 20, style)
    centers = fc.discs[0]
    assert centers[:, 0].max() <= path[20, 0] - 10 + 1e-3       # never ahead of the trailing edge
    assert centers[:, 0].min() == pytest.approx(path[10, 0] - 10, abs=1e-3)
    pts, cols, widths, offsets, closed = fc.lines.packed()
    # ghosts at t - 2, t - 4, ... back to the streak's tail (frame 10): 5 lines, all on the back half
    assert len(offsets) - 1 == 5 and not closed.any()
    for k, (a, b) in enumerate(zip(offsets[:-1], offsets[1:])):
        tau = 20 - 2 * (k + 1)
        assert np.all(pts[a:b, 0] <= path[tau, 0] + 1e-3)
        np.testing.assert_allclose(cols[a:b, 3], 0.6 * (1 - 0.5 * (2 * (k + 1)) / 10), atol=1e-5)
    assert np.all(widths == 2.0)
    assert len(fc.holes) == 1


def test_echoes_outline_the_whole_feature_with_decay():
    ft, path = _moving_ball()
    style = CueStyle.from_style({"streak": STREAK, "ghost": {**GHOST, "enabled": False}, "echo": {**ECHO, "enabled": True}})
    (fc,) = frame_cues(selection(frames=30), track_set(ft), 20, style)
    pts, cols, _, offsets, closed = fc.lines.packed()
    assert len(offsets) - 1 == 3 and closed.all()
    for k, (a, b) in enumerate(zip(offsets[:-1], offsets[1:]), start=1):
        centre = pts[a:b].mean(axis=0)
        np.testing.assert_allclose(centre, path[20 - 4 * k], atol=0.5)
        assert cols[a, 3] == pytest.approx(0.5 * (1 - 0.5 * (k - 1) / 2))


def test_cues_hide_behind_nearer_features_only():
    ball, path = _moving_ball()
    wall = circle_track(np.tile([[100.0, 60.0]], (30, 1)), 15.0, name="wall")
    tracks = track_set(ball, wall)
    sec = line_section(path[2] - (10, 0), path[25] - (10, 0), 2, 25)
    style = CueStyle.from_style({"streak": STREAK, "ghost": GHOST, "echo": ECHO})
    (fc,) = frame_cues(selection(sec), tracks, 20, style, depth=DepthOrder({"ball": 1, "wall": 0}))
    assert fc.feature == "ball" and len(fc.holes) == 2           # itself and the nearer wall
    (fc,) = frame_cues(selection(sec), tracks, 20, style, depth={"ball": 0, "wall": 1})
    assert len(fc.holes) == 1


def test_polylines_pack_empty():
    pts, cols, widths, offsets, closed = Polylines().packed()
    assert pts.shape == (0, 2) and offsets.tolist() == [0] and closed.shape == (0,)
