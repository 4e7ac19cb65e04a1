"""Rendered augmentation cues: a streak's coverage and alpha decay checked against the disc model
on a small framebuffer, and golden frames of two presets on a constructed scene (a diff image is
written on failure; MCFLOW_UPDATE_GOLDEN=1 rewrites them)."""

from __future__ import annotations


import numpy as np
import pytest

from mcflow.cues.frame import frame_cues
from mcflow.presets import load_style
from mcflow.cues.options import CueStyle
from mcflow.render.cues import draw_cues
from mcflow.render.layer import CueLayer
from mcflow.style import resolve

from .goldens import check_golden
from tests.cues.builders import circle_track, line_section, selection, track_set

STREAK = {"width": 8.0, "duration": 32, "color": [1.0, 1.0, 1.0], "opacity": 0.8, "size_decay": 0.0,
          "alpha_decay": 0.5, "spacing": 0.5, "secondary": 0, "jitter": 0.0,
          "fade_in": 0.0, "fade_out": 0.0}
OFF = {"enabled": False, "interval": 2, "spacing_px": 0.0, "spacing": 0.0, "thickness": 2.0, "opacity": 0.5, "decay": 0.5, "speed_threshold": 0.5,
       "count": 2, "color": [1.0, 1.0, 1.0]}


def _expected_streak(width, height, x0, x1, y, radius, alpha_at):
    """The disc model: a pixel keeps the largest coverage x alpha of any disc of the sweep (centres
    every 0.5 px from x0 to x1 on row y), coverage = clamp(r' + 0.5 - d, 0, 1), r' = sqrt(r^2 - 1/12)."""
    cx = np.arange(x0, x1 + 1e-9, 0.5)
    yy, xx = np.mgrid[:height, :width]
    rr = np.sqrt(radius ** 2 - 1 / 12)
    best = np.zeros((height, width))
    for c in cx:
        cov = np.clip(rr + 0.5 - np.hypot(xx - c, yy - y), 0, 1)
        best = np.maximum(best, cov * alpha_at(c))
    return best


def test_streak_coverage_and_alpha_decay(ctx):
    # the section moves 1 px per frame from x = 8 (frame 0) to x = 56 (frame 48); at t = 40 the
    # streak runs from frame 8 (x = 16) to 40 (x = 48), its opacity fading by half over 32 frames
    sec = line_section((8, 16), (56, 16), 0, 48)
    tracks = track_set(circle_track(np.stack([np.arange(49) + 200.0, np.full(49, 16.0)], 1), 3.0),
                       width=64, height=32)
    style = CueStyle.from_style({"streak": STREAK, "ghost": OFF, "echo": OFF})
    with CueLayer(64, 32, ctx=ctx) as layer:
        img = draw_cues(layer, frame_cues(selection(sec, frames=49), tracks, 40, style))
    a = img[..., 3].astype(float) / 255
    want = _expected_streak(64, 32, 16, 48, 16, 4.0, lambda x: 0.8 * (1 - 0.5 * (48 - x) / 32))
    assert np.abs(a - want).max() <= 1.5 / 255
    assert a[16, 48] == pytest.approx(0.8, abs=1 / 255)             # the head: full opacity
    # the tail's pixel: best lit by the disc 3.5 px ahead of it (coverage r' + 0.5 - 3.5)
    assert a[16, 16] == pytest.approx(0.8 * (1 - 0.5 * (48 - 19.5) / 32) * (np.sqrt(16 - 1 / 12) - 3.0),
                                      abs=1 / 255)
    assert a[:11].max() == 0 and a[22:].max() == 0 and a[:, :11].max() == 0 and a[:, 54:].max() == 0
    # white premultiplied: colour equals alpha
    assert np.abs(img[..., :3].astype(int) - img[..., 3:4]).max() <= 1


def test_a_feature_hides_its_own_cues(ctx):
    sec = line_section((8, 16), (56, 16), 0, 48)
    path = np.stack([np.arange(49) + 8.0, np.full(49, 16.0)], 1)
    tracks = track_set(circle_track(path, 6.0), width=64, height=32)
    style = CueStyle.from_style({"streak": STREAK, "ghost": OFF, "echo": OFF})
    with CueLayer(64, 32, ctx=ctx) as layer:
        img = draw_cues(layer, frame_cues(selection(sec, frames=49), tracks, 40, style))
    yy, xx = np.mgrid[:32, :64]
    inside = np.hypot(xx - 48, yy - 16) < 5.5
    assert img[inside].max() == 0 and img[~inside][..., 3].max() > 150


def _scene():
    """A ball on a parabolic arc with two streak sections along its trailing side."""
    T = 40
    t = np.arange(T, dtype=float)
    path = np.stack([20 + 4 * t, 30 + 0.12 * (t - 20) ** 2], 1)
    ft = circle_track(path, 9.0)
    secs = []
    for k, off in enumerate((-5.0, 5.0)):
        pts = path - (path[1] - path[0]) / np.linalg.norm(path[1] - path[0]) * 8 + [0, off]
        from mcflow.cues.model import SmoothSection

        u = np.linspace(0, T - 1, 64)
        curve = np.stack([np.interp(u, t, pts[:, 0]), np.interp(u, t, pts[:, 1])], 1)
        seg = np.linalg.norm(np.diff(curve, axis=0), axis=1)
        arc = np.concatenate([[0], np.cumsum(seg)]) / seg.sum()
        s = np.interp(t, u, arc)
        secs.append(SmoothSection("ball", k, "parabola", np.zeros(6), 0, T - 1, pts, curve, s,
                                  np.zeros(T), np.zeros(T), 0.0))
    return track_set(ft, width=200, height=120), selection(*secs, frames=T)


@pytest.mark.parametrize("preset", ["ghosts", "echoes", "sketchy"])
def test_golden_frames_of_presets(ctx, preset, tmp_path):
    tracks, sel = _scene()
    style = CueStyle.from_style(resolve(load_style(preset), 30))
    with CueLayer(200, 120, ctx=ctx) as layer:
        img = draw_cues(layer, frame_cues(sel, tracks, 30, style))
    check_golden(img, f"cues_{preset}", tmp_path, level=2, share=0.001, worst=24)
    assert img[..., 3].max() > 100, "the frame holds cues"


def test_overlapping_holes_both_hide_the_cues(ctx):
    """A feature's cues are hidden inside every hole, where two holes overlap too (filled one by one,
    not even-odd as one multi-polygon fill would)."""
    from types import SimpleNamespace

    from mcflow.cues.streaks import Polylines

    centres = np.array([[x, 16.0] for x in range(4, 60, 2)], np.float32)
    discs = (centres, np.full(len(centres), 3.0, np.float32), np.tile([[1, 1, 1, 1]], (len(centres), 1)).astype(np.float32))
    a = np.array([[10, 6], [40, 6], [40, 26], [10, 26]], np.float64)
    b = np.array([[30, 6], [54, 6], [54, 26], [30, 26]], np.float64)   # overlaps a over x = 30..40
    group = SimpleNamespace(lines=Polylines(), discs=discs, holes=[a, b], hidden=None)
    with CueLayer(64, 32, ctx=ctx) as layer:
        img = draw_cues(layer, [group])
    alpha = img[..., 3]
    assert alpha[16, 5] > 200                 # outside both holes the streak is drawn
    assert alpha[10:23, 12:52].max() == 0     # inside either, the overlap included, nothing
