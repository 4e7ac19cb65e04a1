"""`composite` in `cells` mode end to end on a tracked crossing: cutting every feature out and putting
it back over the plate changes nothing, the front feature stays over the back one, and no cue of the
back feature (nor of the front one) covers the front feature."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from mcflow import spec
from mcflow.engine.run import Runner
from mcflow.engine.store import Store
from mcflow.nodes import all_ops

GRAPH = """mcflow: 1
style: ghosts
nodes:
  source:     {op: synthetic, params: {scene: crossing, width: 320, height: 180, frames: 30, seed: 4, camera: pan}}
  camera:     {op: camera, inputs: {frames: source}}
  track:      {op: track, inputs: {frames: source, camera: camera}}
  depth:      {op: depth, inputs: {track: track}}
  trails:     {op: trails, inputs: {track: track}}
  sections:   {op: sections, inputs: {trails: trails}}
  select:     {op: select, inputs: {sections: sections}}
  background: {op: background, inputs: {frames: source, track: track}}
  occlusion:  {op: occlusion, inputs: {frames: source, track: track, background: background}}
  render:     {op: render, inputs: {frames: source, select: select, track: track, depth: depth, occlusion: occlusion}}
  nothing:    {op: render, inputs: {frames: source, select: select, track: track, depth: depth}, params: {opacity: 0}}
  composite:  {op: composite, inputs: {frames: source, layer: render, background: background, track: track, depth: depth,
                                       occlusion: occlusion}, params: {mode: cells}}
  roundtrip:  {op: composite, inputs: {frames: source, layer: nothing, background: background, track: track, depth: depth,
                                       occlusion: occlusion}, params: {mode: cells}}
"""


@pytest.mark.slow
def test_cells_go_back_in_depth_order_and_a_round_trip_changes_nothing(tmp_path):
    g = spec.parse_graph(GRAPH, file="g.yaml", path=tmp_path / "g.yaml", ops=all_ops())
    runner = Runner(g, Store(tmp_path / "cache"))
    runner.run(["composite", "roundtrip"])
    scene = runner.value("source").scene()
    out, back, layer = runner.value("composite"), runner.value("roundtrip"), runner.value("render")
    codes = runner.value("depth").codes
    front_name = min(codes, key=codes.get)
    front_label = scene.truth.features.index(front_name) + 1
    assert scene.truth.depth[front_name] == min(scene.truth.depth.values())   # the depth order is right
    overlap_frames = covered = 0
    for t in range(scene.frames):
        frame = scene.frame(t)
        # the round trip (no cues): the frame, to within the rounding of premultiplied "over"
        assert np.abs(back.get(t).astype(int) - frame.astype(int)).max() <= 1, t
        # the front feature as it truly is, 3 px in from its edge: its tracked outline (inside which
        # the cues are hidden) is off by a pixel or two where the other one passes behind it
        front = cv2.erode((scene.mask(t) == front_label).astype(np.uint8), np.ones((7, 7), np.uint8)) > 0
        covered += int((layer.get(t)[..., 3][front] > 0).sum())
        labels = scene.mask(t)
        if (labels > 0).any() and front.any() and scene.truth.visible[front_name][t] > 0.99 and \
                min(scene.truth.visible.values(), key=lambda v: v[t])[t] < 0.9:
            overlap_frames += 1
            # where the front feature is, the output shows it, not the back feature or its cues
            assert np.abs(out.get(t).astype(int) - frame.astype(int))[front].max() <= 1, t
    assert overlap_frames >= 3, "the features never overlapped"
    assert covered == 0, f"{covered} cue pixels on the front feature"
