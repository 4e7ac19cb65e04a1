"""Streaks end as a stroke ends (fade_out: the last curve kept, shortening and fading) and start
fading in; ghosting lines sampled by distance along the path (ghost.spacing_px). Unit checks on
constructed sections, and an end-to-end check on a synthetic bounce: no streak pops in or out."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mcflow.cues.frame import frame_cues
from mcflow.cues.options import CueStyle, StreakStyle
from mcflow.cues.streaks import ghost_times_along, streak_discs, streak_fade, streak_window

from .builders import circle_track, line_section, selection, track_set
from .test_streaks import ECHO, GHOST, STREAK

I3 = np.eye(3)
FADING = {**STREAK, "fade_in": 4.0, "fade_out": 5.0}


def test_an_ended_streak_keeps_its_head_and_shortens_to_nothing():
    sec = line_section((0, 0), (200, 0), 0, 20)
    assert streak_window(sec, 20, 10, 5.0) == (10.0, 20.0)        # the last live frame
    assert streak_window(sec, 21, 10, 5.0) == pytest.approx((12.0, 20.0))
    assert streak_window(sec, 24, 10, 5.0) == pytest.approx((18.0, 20.0))
    assert streak_window(sec, 25, 10, 5.0) is None                # gone after fade_out frames
    assert streak_window(sec, 21, 10) is None                     # no fade: gone at once
    assert streak_window(sec, 21, 10, 5.0, end=15) is None        # ended at 15: gone by 20
    assert streak_window(sec, 17, 10, 5.0, end=15) == pytest.approx((5.0 + 10 * 2 / 5, 15.0))


def test_the_fade_rises_then_falls_and_is_one_between():
    sec = line_section((0, 0), (200, 0), 10, 30)
    got = [streak_fade(sec, t, 4.0, 5.0) for t in (10, 11, 12, 14, 20, 30, 31, 33, 35, 40)]
    assert got == pytest.approx([0.0, 0.25, 0.5, 1.0, 1.0, 1.0, 0.8, 0.4, 0.0, 0.0])
    assert streak_fade(sec, 11, 0.0, 0.0) == 1.0 and streak_fade(sec, 31, 0.0, 0.0) == 0.0


def test_fading_discs_stay_on_the_last_curve_and_fade():
    sec = line_section((0, 50), (200, 50), 0, 20)       # 10 px per frame
    style = StreakStyle.from_section(FADING)
    c20, _, a20 = streak_discs(sec, 20, style, I3)
    c22, r22, a22 = streak_discs(sec, 22, style, I3)
    assert c22[-1] == pytest.approx(c20[-1], abs=1e-4)   # the head stays where the section ended
    assert c22[0, 0] > c20[0, 0] + 30                    # the tail has moved up: 2/5 of the way
    assert a22[:, 3].max() < 0.61 * a20[:, 3].max()      # and it has faded (0.6 of it, and older)
    c1, _, a1 = streak_discs(sec, 1, style, I3)
    c5, _, a5 = streak_discs(sec, 5, style, I3)
    assert a1[:, 3].max() == pytest.approx(0.25 * a5[:, 3].max(), rel=0.05)   # fading in


def test_frame_cues_draw_an_ended_streak_while_it_fades():
    sec = line_section((0, 50), (200, 50), 0, 20)
    tracks = track_set(circle_track(np.stack([np.linspace(0, 300, 31), np.full(31, 50.0)], 1), 8.0), width=400)
    style = CueStyle.from_style({"streak": FADING, "ghost": {**GHOST, "enabled": False}, "echo": ECHO})
    drawn = [len(frame_cues(selection(sec, frames=31), tracks, t, style)) for t in range(18, 28)]
    assert drawn == [1, 1, 1, 1, 1, 1, 1, 0, 0, 0]       # frames 21-24 fade, 25 on: gone


@settings(max_examples=80, deadline=None)
@given(st.lists(st.floats(0.0, 30.0), min_size=2, max_size=12), st.floats(0.5, 8.0), st.floats(0.0, 1.0))
def test_ghost_times_are_spacing_px_apart_along_the_path(steps, spacing, start_frac):
    xs = np.concatenate([[0.0], np.cumsum(steps[1:])])
    frames = np.arange(len(xs), dtype=np.float64)
    path = np.stack([xs, 0.5 * xs], 1)                    # a straight path, speeds varying (pauses too)
    t, start = float(frames[-1]), start_frac * frames[-1]
    taus = ghost_times_along(path, frames, t, start, spacing)
    speed = np.hypot(1.0, 0.5)
    along = lambda tau: np.interp(tau, frames, xs) * speed   # noqa: E731 - arc length at time tau
    assert all(start - 1e-9 <= a < t for a in taus)
    assert np.all(np.diff(taus) < 0)                      # newest first, going back in time
    gaps = np.diff([along(t)] + [along(a) for a in taus])
    np.testing.assert_allclose(gaps, -spacing, atol=1e-6)
    assert along(t) - along(start) - spacing * len(taus) < spacing + 1e-6   # none missed


def test_fast_motion_gets_as_many_ghosting_lines_per_px_as_slow():
    frames = np.arange(11, dtype=np.float64)
    for speed in (2.0, 20.0):
        path = np.stack([frames * speed, np.zeros(11)], 1)
        taus = ghost_times_along(path, frames, 10.0, 0.0, 2.0)
        assert len(taus) == int(round(10 * speed / 2.0))
    assert ghost_times_along(np.zeros((11, 2)), frames, 10.0, 0.0, 2.0) == []   # no motion, no lines


def _cue_pixels(tmp_path, sets):
    from mcflow import spec as _spec
    from mcflow.engine.run import Runner
    from mcflow.engine.store import Store
    from mcflow.engine.worker import load_value
    from mcflow.nodes import all_ops
    from mcflow.resources import data_dir

    g = _spec.parse_graph((data_dir("graphs") / "demo.yaml").read_text(), ops=all_ops(), file="demo.yaml",
                          path=tmp_path / "demo.yaml", overrides=sets)
    r = Runner(g, Store(tmp_path / "c"))
    r.run(["render"])
    layer = load_value(r.store, r.data["render"])
    return np.array([int((layer.get(t)[..., 3] > 0).sum()) for t in range(len(layer))])


def _worst_change(counts, start):
    """The largest change of the cue pixel count between consecutive frames from ``start`` on, as a
    share of the larger of the two, over frame pairs where that is at least a quarter of the
    clip's median (a streak a few pixels long growing is not a pop)."""
    floor = 0.25 * np.median(counts[counts > 0])
    return max(abs(int(b) - int(a)) / max(a, b) for a, b in zip(counts[start:-1], counts[start + 1:])
               if max(a, b) >= floor)


def test_no_streak_pops_in_or_out_on_a_bounce(tmp_path):
    """A ball bouncing under gravity (seed 3: not a clip the defaults were chosen on), streaks only:
    the cue pixel count changes by at most 35 % between consecutive frames, except over the first
    streak.duration frames, where the ball's trail enters the clip. With no fades, it pops by 100 %."""
    sets = ["style=streaks", "source.seed=3", "source.width=320", "source.height=180", "source.frames=60"]
    faded = _cue_pixels(tmp_path, sets)
    assert (faded > 0).sum() >= 55                       # cues in nearly every frame
    assert _worst_change(faded, 15) <= 0.35
    popping = _cue_pixels(tmp_path, sets + ["style.streak.fade_in=0", "style.streak.fade_out=0"])
    assert _worst_change(popping, 15) == 1.0


@pytest.mark.parametrize("speed", [3.0, 25.0])
def test_blur_lays_its_lines_at_most_2_px_apart_at_any_speed(speed):
    """style: blur is a smear at any speed: its ghosting lines (one per sampled time, each the
    trailing edge) are at most 2 px apart along the path, never a comb of outlines."""
    from mcflow.keyframes import resolve
    from mcflow.presets import load_style

    style = CueStyle.from_style(resolve(load_style("blur"), 10))
    assert 0 < style.ghost.spacing_px <= 2.0
    n = 21
    path = np.stack([20.0 + speed * np.arange(n), np.full(n, 60.0)], 1)
    tracks = track_set(circle_track(path, 10.0), width=int(40 + speed * n), height=120)
    sec = line_section(path[0], path[-1], 0, n - 1)
    [cues] = frame_cues(selection(sec, frames=n), tracks, 15, style)
    heads = sorted(float(np.median(p[:, 0])) for p in cues.lines.points)   # each line's place along x
    assert len(heads) >= 10
    assert np.diff(heads).max() <= 2.0 + 1e-6


@pytest.mark.parametrize("speed", [2.0, 12.0])
def test_echoes_by_spacing_sit_a_share_of_the_feature_size_apart_at_any_speed(speed):
    """echo.spacing: echo k is where the feature was k x spacing of its size (the square root of its
    area) back along its path (between frames, interpolated): a fast feature's echoes as close as a slow one's."""
    n = 40
    path = np.stack([20.0 + speed * np.arange(n), np.full(n, 60.0)], 1)
    tracks = track_set(circle_track(path, 10.0), width=int(60 + speed * n), height=120)
    echo = {**ECHO, "enabled": True, "count": 3, "spacing": 0.5}
    style = CueStyle.from_style({"streak": {**STREAK, "opacity": 0.0}, "ghost": {**GHOST, "enabled": False},
                                 "echo": echo})
    [cues] = frame_cues(selection(line_section(path[0], path[-1], 0, n - 1), frames=n), tracks, 35, style)
    size = np.sqrt(np.pi * 10.0 ** 2) * 0.997          # the 48-gon's area is a little under the circle's
    centres = sorted((float(p[:, 0].mean()) for p in cues.lines.points), reverse=True)
    assert len(centres) == 3
    back = path[35, 0] - np.array(centres)
    np.testing.assert_allclose(back, 0.5 * size * np.arange(1, 4), atol=0.1)
