"""The `background` node end to end: a synthetic clip tracked for real, its plate against the exact
clean plate; only the holes are stored."""

from __future__ import annotations

import numpy as np
import pytest

from mcflow import spec
from mcflow.engine.run import Runner
from mcflow.engine.store import Store
from mcflow.nodes import all_ops

GRAPH = """mcflow: 1
nodes:
  source:     {op: synthetic, params: {scene: crossing, width: 240, height: 136, frames: 30, seed: 4, camera: pan}}
  camera:     {op: camera, inputs: {frames: source}}
  track:      {op: track, inputs: {frames: source, camera: camera}}
  background: {op: background, inputs: {frames: source, track: track}, params: {margin: 3}}
"""


@pytest.mark.slow
def test_the_plate_of_a_tracked_clip_matches_the_clean_plate(tmp_path):
    g = spec.parse_graph(GRAPH, file="g.yaml", path=tmp_path / "g.yaml", ops=all_ops())
    runner = Runner(g, Store(tmp_path / "cache"))
    runner.run(["background"])
    plate, scene = runner.value("background"), runner.value("source").scene()
    assert len(plate) == 30 and plate.info["width"] == 240
    errs = []
    for t in (0, 9, 15, 22, 29):
        img = plate.get(t)
        feat = scene.mask(t) > 0
        assert feat.any()
        err = np.abs(img.astype(np.int16) - scene.plate(t).astype(np.int16)).max(axis=2)
        errs.append(err[feat])
        # off the (grown) feature regions the frame is the source's, byte for byte
        p = plate.patch(t)
        box = np.zeros(feat.shape, bool)
        box[p.y0:p.y0 + p.mask.shape[0], p.x0:p.x0 + p.mask.shape[1]] = p.mask
        assert np.array_equal(img[~box], scene.frame(t)[~box])
    e = np.concatenate(errs)
    assert e.mean() <= 6.0 and np.percentile(e, 99) <= 30, (e.mean(), np.percentile(e, 99))
    # only the holes are kept: a small fraction of the frames' pixels
    kept = sum(plate.patch(t).mask.size for t in range(30))
    assert kept < 0.2 * 30 * 240 * 136
    # frame identities name the patch: the same value hashes the same, another frame differently
    assert plate.frame_hash(9) == runner.value("background").frame_hash(9) != plate.frame_hash(10)
