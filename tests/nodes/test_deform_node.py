"""Deformation cues end to end (paper Sec. 4.2): a synthetic ball tracked for real, its collisions
found, its cell squashed and stretched on a warp mesh by the cell compositor."""

from __future__ import annotations

import numpy as np
import pytest

from mcflow import spec
from mcflow.cues.deform import FeatureMotion, frame_mapping
from mcflow.cues.options import DeformStyle
from mcflow.engine.run import Runner
from mcflow.engine.store import Store
from mcflow.nodes import all_ops

GRAPH = """mcflow: 1
style: bounce
nodes:
  source:     {{op: synthetic, params: {{scene: bounce, width: 480, height: 270, frames: 60, seed: {seed},
                                       camera: pan, post: {post}}}}}
  camera:     {{op: camera, inputs: {{frames: source}}}}
  track:      {{op: track, inputs: {{frames: source, camera: camera}}}}
  depth:      {{op: depth, inputs: {{track: track}}}}
  collisions: {{op: collisions, inputs: {{track: track}}}}
  trails:     {{op: trails, inputs: {{track: track}}}}
  sections:   {{op: sections, inputs: {{trails: trails}}}}
  select:     {{op: select, inputs: {{sections: sections}}}}
  background: {{op: background, inputs: {{frames: source, track: track}}}}
  occlusion:  {{op: occlusion, inputs: {{frames: source, track: track, background: background}}}}
  render:     {{op: render, inputs: {{frames: source, select: select, track: track, depth: depth, occlusion: occlusion}},
               params: {{opacity: 0.0}}}}
  composite:  {{op: composite, inputs: {{frames: source, layer: render, background: background, track: track,
                                        depth: depth, occlusion: occlusion, {wire}}}, params: {{mode: cells}}}}
"""


def _run(tmp_path, store, seed=3, post=False, collisions=True, sets=()):
    text = GRAPH.format(seed=seed, post=str(post).lower(), wire="collisions: collisions" if collisions else "")
    g = spec.parse_graph(text, file="g.yaml", path=tmp_path / "g.yaml", overrides=list(sets), ops=all_ops())
    runner = Runner(g, store)
    runner.run(["composite"])
    return runner


def _area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


@pytest.mark.slow
def test_below_v_min_nothing_moves_and_in_flight_the_area_is_kept(tmp_path):
    store = Store(tmp_path / "cache")
    still = _run(tmp_path, store, sets=["style.deform.mode=none"]).value("composite")
    slow = _run(tmp_path, store, collisions=False, sets=["style.deform.v_min=900", "style.deform.v_max=1000"])
    for t in range(60):
        diff = np.abs(slow.value("composite").get(t).astype(int) - still.get(t).astype(int))
        assert diff.max() <= 1, f"frame {t}: nothing should move below v_min ({diff.max()} levels)"
    runner = _run(tmp_path, store)
    track, cols = runner.value("track"), runner.value("collisions")
    ft = track.features["ball"]
    motion = FeatureMotion.of(ft, cols.features["ball"])
    style = DeformStyle.from_section(runner.graph.style["deform"])
    moved_frames = 0
    for t in range(60):
        contour = ft.contour(t, track.homographies[t]).astype(np.float64)
        moved = frame_mapping(ft, track.homographies[t], t, motion, style)
        out = contour if moved is None else moved(contour)
        assert _area(out) == pytest.approx(_area(contour), rel=0.02), f"frame {t}"
        moved_frames += int(np.max(np.hypot(*(out - contour).T)) > 1.0)
    assert moved_frames >= 20, "the ball should be squashed or stretched in a third of the frames or more"
    changed = sum(int(np.abs(runner.value("composite").get(t).astype(int) - still.get(t).astype(int)).max() > 8)
                  for t in range(60))
    assert changed >= 20


@pytest.mark.slow
def test_at_each_bounce_the_ball_squashes_against_the_floor(tmp_path):
    runner = _run(tmp_path, Store(tmp_path / "cache"))
    scene, track, cols = runner.value("source").scene(), runner.value("track"), runner.value("collisions")
    truth = scene.truth
    ft = track.features["ball"]
    motion = FeatureMotion.of(ft, cols.features["ball"])
    style = DeformStyle.from_section(runner.graph.style["deform"])
    bounces = [b for b in truth.bounces["ball"] if 3 <= b <= 56]
    assert len(bounces) >= 2
    for b in bounces:
        t = int(round(b))
        hom = track.homographies[t]
        contour = ft.contour(t, hom).astype(np.float64)
        out = frame_mapping(ft, hom, t, motion, style)(contour)   # the ball moves fast at a bounce
        # the floor in frame t's pixels, from the collision's own plane (contact point, normal)
        c = min(cols.features["ball"], key=lambda c: abs(c.t - b))
        contact = np.array([c.x, c.y]) - c.impact * np.asarray(c.normal)
        img_contact = np.linalg.solve(hom, np.r_[contact, 1.0])
        img_contact = img_contact[:2] / img_contact[2]
        lowest = out[:, 1].max()
        assert abs(lowest - img_contact[1]) <= 1.0, f"bounce {b:.2f}: edge {lowest:.2f}, floor {img_contact[1]:.2f}"
        width, height = np.ptp(out[:, 0]), np.ptp(out[:, 1])
        assert width > 1.1 * height, f"bounce {b:.2f}: not squashed ({width:.1f} x {height:.1f})"


@pytest.mark.slow
def test_the_post_in_front_is_never_warped_while_the_ball_squashes(tmp_path):
    runner = _run(tmp_path, Store(tmp_path / "cache"), seed=11, post=True)
    scene, out = runner.value("source").scene(), runner.value("composite")
    worst = 0
    for t in range(scene.frames):
        post = scene.occluder_mask(t)
        diff = np.abs(out.get(t).astype(np.int16) - scene.frame(t).astype(np.int16)).max(axis=2)
        worst = max(worst, int(diff[post].max()))
    assert worst <= 2, f"the post changed by {worst} levels"
