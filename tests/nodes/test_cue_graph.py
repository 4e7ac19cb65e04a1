"""The augmentation pipeline end to end on the demo graph (synthetic bounce, tracked for real):
streaks and ghosts follow the ball's real path, trail it and are never ahead of it (but for the
streaks of a fall fading after a bounce, on the path travelled); a style edit
reruns only `render` onward."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from mcflow.cli import main
from mcflow.cues.deform import frame_mapping, motions_of
from mcflow.cues.frame import followed_until
from mcflow.cues.options import DeformStyle
from mcflow.engine.run import Runner
from mcflow.engine.store import Store
from mcflow import load_graph

REPO = Path(__file__).resolve().parents[2]
DEMO = REPO / "graphs" / "demo.yaml"
SETS = ["source.frames=60", "source.width=320", "source.height=180"]


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    store = Store(tmp_path_factory.mktemp("cache"))
    g = load_graph(DEMO, SETS)
    runner = Runner(g, store)
    runner.run(["render", "collisions"])
    return runner, g


@pytest.mark.slow
def test_demo_cues_trail_the_ball_on_its_real_path(demo):
    runner, g = demo
    truth = runner.value("source").scene().truth
    centre = np.asarray(truth.center["ball"], np.float64)
    radius = float(truth.radius["ball"])
    layer = runner.value("render")
    sel = runner.value("select")
    assert 1 <= len(sel.sections) and all(sec.feature == "ball" for sec in sel.sections)
    style = g.style
    half = 0.5 * max(float(style["streak"]["width"]), float(style["ghost"]["thickness"]))
    duration = int(style["streak"]["duration"])
    track = runner.value("track")
    motion = motions_of(track, runner.value("collisions"))["ball"]
    deform = DeformStyle.from_section(style["deform"])
    # after a turn (a bounce, an apex) the streaks before it fade where they were drawn, on the path
    # already travelled (streak.fade_out frames after each ends): the ball may pass through them
    fade_out = float(style["streak"]["fade_out"])
    ft = track.features["ball"]

    def fading(t):
        return any(sec.t0 < t and (end := followed_until(sec, ft, t)) < t < end + fade_out for sec in sel.sections)

    drawn = 0
    for t in range(2, len(layer)):
        a = layer.get(t)[..., 3]
        ys, xs = np.nonzero(a > 24)
        if len(xs) == 0:
            continue
        drawn += 1
        p = np.stack([xs, ys], 1).astype(np.float64)
        v = centre[t] - centre[t - 1]
        speed = np.linalg.norm(v)
        past = centre[max(0, t - duration - 1): t + 1]
        if speed > 1.0:   # never ahead of the ball: behind its centre along the motion (+ stroke, AA) ...
            front = (p - centre[t]) @ (v / speed) > half + 2.0
            if front.any():  # ... but for the tail of a streak round a turn (an apex), which lies on
                # the path already travelled and away from the ball
                far = np.linalg.norm(p[front] - centre[t], axis=1).min()
                on = np.min(np.linalg.norm(p[front][:, None, :] - past[None, :-2, :], axis=2), axis=1)
                assert (fading(t) or far >= radius + half) and on.max() <= radius + half + 2.0, (t, far, on.max())
        # on the ball's real path over the streak's duration (within the ball's radius + stroke)
        d = np.min(np.linalg.norm(p[:, None, :] - past[None, :, :], axis=2), axis=1)
        assert np.percentile(d, 99) <= radius + half + 2.0, (t, np.percentile(d, 99))
        # never over the ball itself, as the demo's squash and stretch deforms it (its cues with it)
        hom = track.homographies[t]
        outline = track.features["ball"].contour(t, hom).astype(np.float64)
        moved = frame_mapping(track.features["ball"], hom, t, motion, deform)
        outline = (outline if moved is None else moved(outline)).astype(np.float32)
        depth = np.array([cv2.pointPolygonTest(outline, (float(x), float(y)), True) for x, y in p])
        assert not (depth > 2.0).any(), (t, float(depth.max()))
    assert drawn >= 0.6 * (len(layer) - 2), f"cues drawn in only {drawn} frames"


@pytest.mark.slow
def test_streak_width_edit_reruns_only_render_onward(workdir):
    sets = [a for s in ["source.frames=24", "source.width=160", "source.height=96"] for a in ("--set", s)]
    assert main(["run", str(DEMO), *sets, "-q", "--report", "r1.json"]) == 0
    assert main(["run", str(DEMO), *sets, "--set", "style.streak.width=10", "-q", "--report", "r2.json"]) == 0
    st = {k: v["status"] for k, v in json.loads((workdir / "r2.json").read_text())["nodes"].items()}
    for name in ("source", "camera", "track", "trails", "sections", "select"):
        assert st[name] == "cached", (name, st)
    assert st["render"] == "computed" and st["write"] == "computed"
