"""graphs/track.yaml end to end on a synthetic clip it has never seen: export schema and accuracy."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from mcflow.cli import main

REPO = Path(__file__).resolve().parents[2]
TRACK = REPO / "graphs" / "track.yaml"

FRAME_KEYS = {"t", "cx", "cy", "s", "theta", "u", "v", "occluded", "lost", "confidence"}


@pytest.mark.slow
def test_track_graph_exports_the_schema_and_tracks_the_crossing(workdir):
    assert main(["synth", "crossing", "-o", "c.mp4", "--outlines", "o.json", "--truth", "truth.json",
                 "--frames", "48", "--size", "480x270", "--camera", "pan", "--lighting", "0.3",
                 "--noise", "2", "--seed", "0"]) == 0
    sets = ["--set", "source.path=c.mp4", "--set", "track.outlines=o.json"]
    assert main(["run", str(TRACK), *sets, "-q"]) == 0
    for out in ("track_overlay.mp4", "camera.png", "depth.png"):
        assert (workdir / out).stat().st_size > 0, out
    assert main(["export", str(TRACK), "track", *sets, "-o", "tracks.json"]) == 0
    js = json.loads((workdir / "tracks.json").read_text())
    assert set(js) == {"fps", "frames", "width", "height", "features", "camera"}
    assert (js["frames"], js["width"], js["height"], js["fps"]) == (48, 480, 270, 30.0)
    assert len(js["camera"]) == 48 and np.asarray(js["camera"]).shape == (48, 3, 3)
    assert set(js["features"]) == {"ball", "box"}
    for feat in js["features"].values():
        assert len(feat["frames"]) == 48
        assert set(feat["frames"][0]) == FRAME_KEYS
        assert [f["t"] for f in feat["frames"]] == list(range(48))
    truth = json.loads((workdir / "truth.json").read_text())
    assert main(["export", str(TRACK), "depth", *sets, "-o", "depth.json"]) == 0
    order = json.loads((workdir / "depth.json").read_text())
    assert order["depth"] == truth["depth"], "the box passes in front of the ball"
    assert order["edges"] and all(a == "box" for a, _, _ in order["edges"])
    for name in ("ball", "box"):
        est = np.array([[f["cx"], f["cy"]] for f in js["features"][name]["frames"]])
        gt = np.asarray(truth["center"][name])
        vis = np.asarray(truth["visible"][name])
        err = np.linalg.norm(est - gt, axis=1)
        assert np.median(err[vis > 0.8]) <= 1.0, (name, np.median(err[vis > 0.8]))
        assert np.percentile(err[vis > 0.8], 95) <= 3.0
        hidden = vis < 0.5
        if hidden.any():
            assert np.median(err[hidden]) <= 3.0
            occ = np.array([f["occluded"] for f in js["features"][name]["frames"]])
            assert occ[hidden].mean() > 0.5, "the hidden stretch is flagged occluded"


@pytest.mark.slow
def test_the_flow_measurement_is_a_track_param_and_keeps_the_crossing_tracked(workdir):
    assert main(["synth", "crossing", "-o", "c.mp4", "--outlines", "o.json", "--truth", "truth.json",
                 "--frames", "48", "--size", "480x270", "--camera", "pan", "--lighting", "0.3",
                 "--noise", "2", "--seed", "3"]) == 0
    sets = ["--set", "source.path=c.mp4", "--set", "track.outlines=o.json", "--set", "track.flow=true"]
    assert main(["export", str(TRACK), "track", *sets, "-o", "tracks.json"]) == 0
    assert main(["export", str(TRACK), "depth", *sets, "-o", "depth.json"]) == 0
    js = json.loads((workdir / "tracks.json").read_text())
    truth = json.loads((workdir / "truth.json").read_text())
    assert json.loads((workdir / "depth.json").read_text())["depth"] == truth["depth"]
    for name in ("ball", "box"):
        est = np.array([[f["cx"], f["cy"]] for f in js["features"][name]["frames"]])
        err = np.linalg.norm(est - np.asarray(truth["center"][name]), axis=1)
        vis = np.asarray(truth["visible"][name])
        assert np.median(err[vis > 0.8]) <= 1.0 and np.percentile(err[vis > 0.8], 95) <= 3.0, name
        if (vis < 0.5).any():
            assert np.median(err[vis < 0.5]) <= 3.0, name


@pytest.mark.slow
def test_camera_can_exclude_the_outlined_features(workdir):
    assert main(["synth", "bounce", "-o", "c.mp4", "--outlines", "o.json", "--truth", "truth.json",
                 "--frames", "24", "--size", "320x180", "--camera", "panzoom"]) == 0
    sets = ["--set", "source.path=c.mp4", "--set", "camera.exclude=o.json"]
    assert main(["export", str(TRACK), "camera", *sets, "-o", "cam.json"]) == 0
    est = np.asarray(json.loads((workdir / "cam.json").read_text())["homographies"])
    truth = np.asarray(json.loads((workdir / "truth.json").read_text())["camera"])
    from mcflow.vision.camera import reprojection_error

    err = [np.median(reprojection_error(e, t, 320, 180)) for e, t in zip(est, truth)]
    assert np.median(err) <= 0.5
