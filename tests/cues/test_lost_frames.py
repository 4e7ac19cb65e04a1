"""Frames where the tracker lost a feature draw nothing for it: no trailing edge or trail across the
gap, no cues, no cell, no plate hole, no deformation (issue 13, item 3: the cues skip lost frames)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from mcflow.cues.deform import FeatureMotion, frame_mapping
from mcflow.cues.frame import frame_cues
from mcflow.cues.speed import chord_velocity, followed_velocity
from mcflow.cues.trails import correspondence_trails
from mcflow.cues.options import CueStyle, DeformStyle
from mcflow.presets import load_style
from mcflow.render.cells import cut_cells
from mcflow.style import resolve
from mcflow.vision.plate import swept_mask

from .builders import circle_track, line_section, selection, track_set

T = 30
LOST = np.zeros(T, bool)
LOST[12:18] = True


def _moving(lost=None):
    path = np.stack([20.0 + 4.0 * np.arange(T), np.full(T, 60.0)], axis=1)
    if lost is not None:   # held where lost, as the tracker reports it, then on again elsewhere
        path[lost] = path[np.flatnonzero(lost)[0] - 1]
    ft = circle_track(path, 8.0, n=40)
    return ft if lost is None else replace(ft, lost=lost)


def test_followed_velocity_is_the_chord_velocity_of_each_followed_run():
    p = np.stack([np.arange(T) ** 1.5, np.zeros(T)], axis=1)
    got = followed_velocity(p, LOST, 4.0)
    assert np.all(got[LOST] == 0.0)
    assert np.allclose(got[:12], chord_velocity(p[:12], 4.0))
    assert np.allclose(got[18:], chord_velocity(p[18:], 4.0))
    assert np.allclose(followed_velocity(p, np.zeros(T, bool), 4.0), chord_velocity(p, 4.0))


def test_no_trail_reaches_into_or_across_a_lost_run():
    ft = _moving(LOST)
    trails = correspondence_trails(ft)
    assert trails, "the followed runs still have their trails"
    for tr in trails:
        frames = np.arange(tr.t0, tr.t0 + len(tr.points))
        assert not LOST[frames].any(), (tr.t0, len(tr.points))
    assert any(tr.t0 + len(tr.points) - 1 < 12 for tr in trails) and any(tr.t0 >= 18 for tr in trails)


def test_a_lost_feature_has_no_cues_cell_hole_or_deformation():
    ft = _moving(LOST)
    tracks = track_set(ft, width=200, height=120)
    sel = selection(line_section([20.0, 60.0], [120.0, 60.0], 0, 25), frames=T)
    style = CueStyle.from_style(resolve(load_style("streaks"), 14))
    frame = np.full((120, 200, 3), 90, np.uint8)
    drawn = {}
    for t in (10, 14):
        cues = frame_cues(sel, tracks, t, style)
        cells = cut_cells(frame, tracks, t)
        hole = swept_mask(ft, t, tracks.homographies, (200, 120))
        drawn[t] = (len(cues), len(cells), int(hole.sum()))
    assert drawn[10][1] == 1 and drawn[10][2] > 150, "followed: a cell and a hole"
    assert drawn[14] == (0, 0, 0), "lost: nothing"
    motion = FeatureMotion.of(ft)
    assert not motion.valid[LOST].any()
    squash = DeformStyle("squash", 0.5, 0.5, 2.0, 1.5, 10.0, 1.5)
    assert frame_mapping(ft, np.eye(3), 10, motion, squash) is not None
    assert frame_mapping(ft, np.eye(3), 14, motion, squash) is None
