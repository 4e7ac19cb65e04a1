"""The `occlusion` node end to end: a ball tracked for real passes behind a static post (`synthetic`
with `post: true`, its exact mask known); its streaks and ghosts pass behind the post too."""

from __future__ import annotations

import numpy as np
import pytest

from mcflow import spec
from mcflow.engine.run import Runner
from mcflow.engine.store import Store
from mcflow.nodes import all_ops

GRAPH = """mcflow: 1
style: ghosts
nodes:
  source:     {{op: synthetic, params: {{scene: bounce, width: 640, height: 360, frames: 90, seed: {seed}, post: true}}}}
  camera:     {{op: camera, inputs: {{frames: source}}}}
  track:      {{op: track, inputs: {{frames: source, camera: camera}}}}
  depth:      {{op: depth, inputs: {{track: track}}}}
  trails:     {{op: trails, inputs: {{track: track}}}}
  sections:   {{op: sections, inputs: {{trails: trails}}}}
  select:     {{op: select, inputs: {{sections: sections}}}}
  background: {{op: background, inputs: {{frames: source, track: track}}}}
  occlusion:  {{op: occlusion, inputs: {{frames: source, track: track, background: background}}}}
  render:     {{op: render, inputs: {{frames: source, select: select, track: track, depth: depth, occlusion: occlusion}}}}
  plain:      {{op: render, inputs: {{frames: source, select: select, track: track, depth: depth}}}}
  composite:  {{op: composite, inputs: {{frames: source, layer: render}}}}
"""


@pytest.mark.slow
# Seed 7 passes behind the post slowly, its streaks (beside it, over the top of its arc) reaching the
# post before the ball does; seed 2 leaves it low down; seed 11 bounces on the floor by the post's
# foot as it leaves it (nothing moved beyond the foot: the buffer's post is followed down it).
@pytest.mark.parametrize("seed", [2, 7, 11])
def test_cues_pass_behind_a_post_the_ball_passed_behind(tmp_path, seed):
    g = spec.parse_graph(GRAPH.format(seed=seed), file="g.yaml", path=tmp_path / "g.yaml", ops=all_ops())
    runner = Runner(g, Store(tmp_path / "cache"))
    runner.run(["composite", "plain"])
    scene, out = runner.value("source").scene(), runner.value("composite")
    plain = runner.value("plain")
    changed_frames, inside, both_sides, covered_before = 0, 0, 0, 0
    for t in range(scene.frames):
        post = scene.occluder_mask(t)
        diff = np.abs(out.get(t).astype(np.int16) - scene.frame(t).astype(np.int16)).max(axis=2)
        changed_frames += int(diff[post].max() > 2)
        cue = diff > 8
        inside += int((cue & post).sum())
        cols = np.nonzero(post.any(axis=0))[0]
        xs = np.nonzero(cue.any(axis=0))[0]
        if len(xs) and (xs < cols.min() - 2).any() and (xs > cols.max() + 2).any():
            both_sides += 1          # the streaks reappear beyond the post
        covered_before += int(((plain.get(t)[..., 3] > 0) & post).sum())
    print(f"seed {seed}: cue px on the post {covered_before} without the buffer, {inside} with it; "
          f"post changed in {changed_frames} frames; cues on both sides in {both_sides}")
    assert covered_before > 500, "without the buffer the cues would cover the post"
    assert inside == 0, f"{inside} cue pixels on the post ({covered_before} without the buffer)"
    assert changed_frames == 0, f"the post changed in {changed_frames} frames"
    assert both_sides >= 3, f"cues on both sides of the post in only {both_sides} frames"
    # the post was in front before the first frame that found it: the buffer, run from the end too,
    # already holds it there
    occ = runner.value("occlusion")
    first = next(t for t in range(scene.frames) if occ.in_front("ball", t).any())
    assert first > 0
    held = occ.hidden("ball", first - 1)
    assert held is not None and (held & scene.occluder_mask(first - 1)).sum() >= 0.5 * occ.in_front("ball", first).sum()


@pytest.mark.slow
def test_the_ball_behind_the_post_is_re_textured_with_its_own_colours(tmp_path):
    from mcflow.synth import make_scene

    g = spec.parse_graph(GRAPH.format(seed=3), file="g.yaml", path=tmp_path / "g.yaml", ops=all_ops())
    runner = Runner(g, Store(tmp_path / "cache"))
    runner.run(["occlusion"])
    scene, occ = runner.value("source").scene(), runner.value("occlusion")
    params = dict(scene.params)
    params.pop("post")
    bare = make_scene(**params)          # the same scene without the post: the ball's true colours
    ours, post = [], []
    for t in range(scene.frames):
        front = occ.in_front("ball", t)
        if not front.any():
            continue
        texture = np.zeros(front.shape + (3,), np.uint8)
        texture[front] = occ.texture_behind("ball", t)
        ball = front & (bare.mask(t) == 1)
        truth = bare.frame(t)[ball].astype(int)
        ours.append(np.abs(texture[ball].astype(int) - truth).max(axis=1))
        post.append(np.abs(scene.frame(t)[ball].astype(int) - truth).max(axis=1))
    ours, post = np.concatenate(ours), np.concatenate(post)
    assert len(ours) > 1000
    # a striped, dotted, spinning ball taken from other frames through its LCAT: most of it right
    # to within its texture's edges, far from the post's own colours that it replaces
    assert np.median(ours) <= 0.25 * np.median(post), (np.median(ours), np.median(post))
