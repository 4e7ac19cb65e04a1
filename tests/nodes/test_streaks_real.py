"""graphs/streaks.yaml on a real clip (pingpong_bounce of the shared data, outlined by one frame's
mask): streaks are drawn, lie on the ball's ground-truth path behind it, and never over it."""

from __future__ import annotations

import csv
from pathlib import Path

import cv2
import numpy as np
import pytest

from mcflow.engine.run import Runner
from mcflow.engine.store import Store
from mcflow import load_graph

REPO = Path(__file__).resolve().parents[2]
CLIP = REPO.parent / "shared" / "data" / "pingpong_bounce"

pytestmark = pytest.mark.skipif(not CLIP.is_dir(), reason="needs ../shared/data/pingpong_bounce")


@pytest.mark.slow
def test_streaks_graph_on_the_pingpong_clip(tmp_path):
    sets = [f"source.path={CLIP / 'frames'}", f"track.outlines={CLIP / 'masks' / '00012.png'}",
            "track.names=[ball]", "track.frame=12", f"write.path={tmp_path / 'out.mp4'}",
            f"diagram.path={tmp_path / 'sections.png'}"]
    runner = Runner(load_graph(REPO / "graphs" / "streaks.yaml", sets), Store(tmp_path / "cache"))
    runner.run()
    assert (tmp_path / "out.mp4").stat().st_size > 10_000
    assert cv2.imread(str(tmp_path / "sections.png")).shape[1] == 3 * 640
    with open(CLIP / "centers.csv") as f:
        centre = np.array([[float(r["cx"]), float(r["cy"])] for r in csv.DictReader(f)])
    layer = runner.value("render")
    drawn = over_ball = total = 0
    for t in range(13, 110):   # the ball is bouncing (it leaves the frame after ~117)
        ys, xs = np.nonzero(layer.get(t)[..., 3] > 24)
        if len(xs) == 0:
            continue
        drawn += 1
        p = np.stack([xs, ys], 1).astype(np.float64)
        mask = cv2.imread(str(CLIP / "masks" / f"{t:05d}.png"), cv2.IMREAD_GRAYSCALE) > 0
        # the cues are hidden inside the *tracked* outline, a few px off the true one at 40 px/frame
        core = cv2.erode(mask.astype(np.uint8), np.ones((17, 17), np.uint8)) > 0
        over_ball += int(core[ys, xs].sum())
        total += len(xs)
        radius = np.sqrt(mask.sum() / np.pi)
        past = centre[max(0, t - 20): t + 1]
        d = np.min(np.linalg.norm(p[:, None] - past[None], axis=2), axis=1)
        assert np.percentile(d, 95) <= radius + 8, (t, np.percentile(d, 95), radius)
    assert drawn >= 20, f"streaks in only {drawn} frames"
    assert over_ball <= 0.01 * total, f"{over_ball} of {total} cue pixels lie over the ball's core"
