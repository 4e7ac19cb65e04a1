"""The feature tracker on synthetic scenes through H.264, with the true camera homographies."""

import numpy as np
import pytest

import mcflow.io as mio
from mcflow.synth import make_scene
from mcflow.vision.lcat import lcat_matrix
from mcflow.vision.polygons import shrink_wrap
from mcflow.vision.interpolate import interpolate_occluded
from mcflow.vision.tracker import track_features
from tests.vision.sources import Progress, Source

W, H, T = 640, 360, 48


def _wrapped(image, outlines):
    """The user's rough outlines shrink-wrapped to the features, as the `track` node does."""
    return {k: shrink_wrap(image, v) for k, v in outlines.items()}


def _h264(scene, tmp_path_factory):
    path = tmp_path_factory.mktemp("clips") / f"{scene.kind}_{scene.params['camera']}.mp4"
    with mio.VideoWriter(path, scene.width, scene.height, 30) as w:
        for t in range(len(scene)):
            w.write(scene.frame(t))
    return mio.open_frames(path)


@pytest.fixture(scope="module", params=["pan", "panzoom"])
def crossing(request, tmp_path_factory):
    sc = make_scene("crossing", width=W, height=H, frames=T, camera=request.param, lighting=0.3, noise=2.0)
    reader = _h264(sc, tmp_path_factory)
    tracks = track_features(Source(reader), sc.truth.camera, _wrapped(reader[0], sc.outlines), 0)
    reader.close()
    return sc, tracks


@pytest.fixture(scope="module")
def bounce(tmp_path_factory):
    sc = make_scene("bounce", width=W, height=H, frames=T, camera="pan", lighting=0.3, noise=2.0)
    reader = _h264(sc, tmp_path_factory)
    tracks = track_features(Source(reader), sc.truth.camera, _wrapped(reader[0], sc.outlines), 0)
    reader.close()
    return sc, tracks


def _errors(sc, tracks, name):
    return np.linalg.norm(tracks[name].centroid(sc.truth.camera) - sc.truth.center[name], axis=1)


def test_crossing_centroids_while_visible(crossing):
    sc, tracks = crossing
    for name in ("ball", "box"):
        err = _errors(sc, tracks, name)
        vis = sc.truth.visible[name] > 0.8
        assert np.median(err[vis]) <= 1.0, name
        assert np.percentile(err[vis], 95) <= 3.0, name


def test_crossing_occlusion_is_flagged_and_interpolated(crossing):
    sc, tracks = crossing
    vis = sc.truth.visible["ball"]
    hidden = vis < 0.5
    assert hidden.sum() >= 3
    assert np.median(_errors(sc, tracks, "ball")[hidden]) <= 3.0
    assert tracks["ball"].occluded[np.argmin(vis)]             # the middle of the crossing
    assert tracks["ball"].occluded[hidden].mean() >= 0.5
    assert not tracks["ball"].occluded[vis > 0.95].any()
    assert not tracks["box"].occluded.any()                     # the front box is never hidden
    assert tracks["box"].confidence.min() > 0.5


def test_crossing_angle_and_scale_track_truth(crossing):
    sc, tracks = crossing
    for name in ("ball", "box"):
        vis = sc.truth.visible[name] > 0.8
        lc = tracks[name].lcat
        assert np.abs(lc[vis, 1] - sc.truth.angle[name][vis]).max() < 0.03, name
        assert np.abs(lc[vis, 0] / sc.truth.scale[name][vis] - 1).max() < 0.02, name


def test_track_contract(crossing):
    sc, tracks = crossing
    tr = tracks["box"]
    assert tr.lcat.shape == (T, 4) and tr.confidence.shape == tr.error.shape == tr.occluded.shape == (T,)
    assert np.allclose(tr.lcat[0], [1, 0, 0, 0]) and tr.confidence[0] == 1.0
    assert tr.contour_ref.dtype == np.float32 and tr.contour_ref.shape[1] == 2
    assert np.all((tr.confidence >= 0) & (tr.confidence <= 1)) and np.all(tr.error >= 0)


def test_bounce_through_collisions(bounce):
    sc, tracks = bounce
    assert len(sc.truth.bounces["ball"]) >= 1
    err = _errors(sc, tracks, "ball")
    vis = sc.truth.visible["ball"] > 0.8
    assert np.median(err[vis]) <= 1.0 and np.percentile(err[vis], 95) <= 3.0
    assert np.abs(tracks["ball"].lcat[vis, 1] - sc.truth.angle["ball"][vis]).max() < 0.05


def test_backward_from_a_later_outline_frame():
    sc = make_scene("pendulum", width=320, height=180, frames=24, camera="panzoom", lighting=0.3, noise=2.0)
    tr = sc.truth
    f = 12
    # The frame-F outline in image coordinates: the frame-0 outline carried by the true motion.
    m = np.linalg.inv(tr.camera[f]) @ lcat_matrix(*tr.lcat["bob"][f]) @ tr.camera[0]
    poly = sc.outlines["bob"] @ m[:2, :2].T + m[:2, 2]
    frames = Source(sc)
    track = track_features(frames, tr.camera, _wrapped(sc.frame(f), {"bob": poly}), f)["bob"]
    err = np.linalg.norm(track.centroid(tr.camera) - tr.center["bob"], axis=1)
    assert np.median(err) < 1.0 and err.max() < 3.0
    assert np.allclose(track.lcat[f], [1, 0, 0, 0])


def test_one_frame_clip_and_progress():
    sc = make_scene("bounce", width=160, height=90, frames=1)
    bar = Progress()
    out = track_features(Source(sc), sc.truth.camera, _wrapped(sc.frame(0), sc.outlines), 0, progress=bar)
    tr = out["ball"]
    assert tr.lcat.shape == (1, 4) and not tr.occluded[0]
    assert bar.ticks == [1, "closed"]


def test_interpolate_occluded_is_linear_between_neighbours_and_holds_ends():
    q = np.array([[0.0, 0.0, 0.0, 0.0], [9, 9, 9, 9], [9, 9, 9, 9], [0.3, 0.6, 30, -3], [5, 5, 5, 5]])
    occ = np.array([False, True, True, False, True])
    out = interpolate_occluded(q, occ)
    assert np.allclose(out[1], [0.1, 0.2, 10, -1]) and np.allclose(out[2], [0.2, 0.4, 20, -2])
    assert np.allclose(out[4], q[4])          # past the last visible frame: left to the filter


def test_bad_arguments():
    sc = make_scene("bounce", width=64, height=48, frames=2)
    frames = Source(sc)
    with pytest.raises(ValueError, match="points"):
        track_features(frames, sc.truth.camera, sc.outlines, points="sift")
    with pytest.raises(ValueError, match="homographies"):
        track_features(frames, sc.truth.camera[:1], sc.outlines)
