"""The tracker on real video: the soccer ball of DAVIS ``soccerball`` (a white-and-blue ball rolling
across grass and behind a tree at ~3-7), frames 0-23, against its human GT masks and OpenCV CSRT."""

import csv
from pathlib import Path

import cv2
import numpy as np
import pytest

from mcflow.io import open_frames
from mcflow.vision.polygons import shrink_wrap
from mcflow.vision.tracker import track_features
from tests.vision.sources import Source

CLIP = Path(__file__).parents[2].parent / "shared" / "data" / "davis_soccerball"
T = 24


def _rough_outline(mask):
    """A user-like polygon: the GT mask dilated by 5 px, simplified to ~30 points."""
    m = cv2.dilate(mask.astype(np.uint8), cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (11, 11)))
    c = max(cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)[0], key=cv2.contourArea)
    return cv2.approxPolyDP(c, 2.0, True)[:, 0].astype(np.float32)


@pytest.fixture(scope="module")
def soccer():
    # Missing data is a failure, not a skip: this test guards real-video behaviour.
    assert (CLIP / "frames").is_dir() and (CLIP / "centers.csv").is_file(), f"real clip missing: {CLIP}"
    gt = np.full((T, 2), np.nan)
    with open(CLIP / "centers.csv", newline="") as f:
        for r in csv.DictReader(f):
            if int(r["frame"]) < T:
                gt[int(r["frame"])] = float(r["cx"]), float(r["cy"])
    mask = cv2.imread(str(CLIP / "masks" / "00000.png"), cv2.IMREAD_UNCHANGED) > 0
    outline = _rough_outline(mask)
    reader = open_frames(CLIP / "frames", fps=24)   # DAVIS states no rate (meta.json "fps": null)
    frames = Source(reader, T)
    hom = np.tile(np.eye(3), (T, 1, 1))   # the camera is static (sub-pixel shift)
    track = track_features(frames, hom, {"ball": shrink_wrap(frames.get(0), outline)}, 0)["ball"]
    ours = np.linalg.norm(track.centroid(hom) - gt, axis=1)
    x, y, w, h = cv2.boundingRect(outline.astype(np.int32))
    csrt = cv2.TrackerCSRT.create()
    csrt.init(cv2.cvtColor(frames.get(0), cv2.COLOR_RGB2BGR), (x, y, w, h))
    theirs = [np.hypot(x + w / 2 - gt[0, 0], y + h / 2 - gt[0, 1])]
    for t in range(1, T):
        ok, b = csrt.update(cv2.cvtColor(frames.get(t), cv2.COLOR_RGB2BGR))
        if ok:
            x, y, w, h = b
        theirs.append(np.hypot(x + w / 2 - gt[t, 0], y + h / 2 - gt[t, 1]))
    reader.close()
    return ours, np.array(theirs), track


def test_soccer_ball_is_not_lost(soccer):
    """Measured: median 7.6 px over frames 0-23 (CSRT 17.6 px; the GT is the visible part, so
    behind the tree and pole it jumps); 19.7 px before the colour-posterior term, and before the
    adaptive appearance model, the luminance contrast channel and the coasting limits the ball
    was lost from frame 4 (median > 300 px)."""
    ours, _, track = soccer
    assert np.isfinite(ours).all()
    assert np.median(ours) < 30.0
    assert np.median(ours[:3]) < 10.0


def test_soccer_ball_beats_csrt(soccer):
    """The colour-posterior term (interior on the ball's colours, a ring around it off them) keeps
    the rolling ball's position and scale through the texture change and the tree."""
    ours, theirs, _ = soccer
    assert np.median(ours) < 0.8 * np.median(theirs)
