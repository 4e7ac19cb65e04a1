"""Loss and re-acquisition (issue 13, item 3) on the hard synthetic scenes, through H.264 with lighting
and noise: a feature that leaves the frame is flagged lost (its pose held, nothing drawn), found
again over the frame when it comes back, and one that the local search left behind an occluder is
found where it really is."""

import numpy as np
import pytest

import mcflow.io as mio
from mcflow.synth import make_scene
from mcflow.vision.polygons import shrink_wrap
from mcflow.vision.interpolate import interpolate_occluded
from mcflow.vision.tracker import track_features
from mcflow.vision.tracks import FeatureTrack, TrackSet
from tests.vision.sources import Source

W, H, T = 480, 270, 60


def _tracked(kind, seed, tmp_path_factory):
    sc = make_scene(kind, width=W, height=H, frames=T, seed=seed, camera="pan", lighting=0.3, noise=2.0)
    path = tmp_path_factory.mktemp("clips") / f"{kind}_{seed}.mp4"
    with mio.VideoWriter(path, W, H, 30) as w:
        for t in range(T):
            w.write(sc.frame(t))
    reader = mio.open_frames(path)
    outlines = {k: shrink_wrap(reader[0], v) for k, v in sc.outlines.items()}
    tracks = track_features(Source(reader), sc.truth.camera, outlines, 0)
    reader.close()
    return sc, tracks


@pytest.fixture(scope="module", params=[0, 7])
def exit_scene(request, tmp_path_factory):
    return _tracked("exit", request.param, tmp_path_factory)


@pytest.fixture(scope="module")
def grow_scene(tmp_path_factory):
    return _tracked("grow", 0, tmp_path_factory)


def _errors(sc, ft, name):
    return np.linalg.norm(ft.centroid(sc.truth.camera) - sc.truth.center[name], axis=1)


def test_leaving_the_frame_is_flagged_lost_within_three_frames(exit_scene):
    sc, tracks = exit_scene
    vis, lost = sc.truth.visible["ball"], tracks["ball"].lost
    gone = np.flatnonzero(vis == 0.0)
    assert lost[gone[0]: gone[0] + 3].any(), "flagged within 3 frames of being wholly out"
    assert lost[gone[0] + 3: gone[-1] + 1].all(), "and stays lost while out of view"
    assert not lost[: gone[0]][vis[: gone[0]] >= 0.99].any(), "never lost while wholly in view before it left"


def test_coming_back_is_reacquired_within_three_frames(exit_scene):
    sc, tracks = exit_scene
    vis, ft = sc.truth.visible["ball"], tracks["ball"]
    back = np.flatnonzero((vis >= 0.5) & (np.arange(T) > np.flatnonzero(vis == 0.0)[-1]))[0]
    assert not ft.lost[back + 3:].any(), "re-acquired within 3 frames of being half back in view"
    followed = (vis >= 0.99) & ~ft.lost
    err = _errors(sc, ft, "ball")
    assert np.median(err[followed]) <= 1.0 and np.percentile(err[followed], 95) <= 3.0
    # the pose after re-acquisition is the right one, rotation included (it came back turned)
    after = np.arange(T) > back + 3
    dth = np.angle(np.exp(1j * (ft.lcat[after, 1] - (sc.truth.angle["ball"][after] - sc.truth.angle["ball"][0]))))
    assert np.abs(dth).max() < 0.1
    assert ft.confidence[after].min() > 0.75


def test_lost_frames_are_held_unconfident_and_never_occluded(exit_scene):
    sc, tracks = exit_scene
    ft = tracks["ball"]
    assert not (ft.lost & ft.occluded).any()
    assert ft.confidence[ft.lost].max() < 0.5, "never a confident position off the object"
    runs = np.flatnonzero(np.diff(ft.lost.astype(int)) == 1) + 1
    for a in runs:   # held at the pose the loss began with
        b = a + int(np.argmin(ft.lost[a:])) if not ft.lost[a:].all() else T
        assert np.allclose(ft.lcat[a:b], ft.lcat[a])
    assert not tracks["box"].lost.any() and tracks["box"].confidence.min() > 0.75


def test_the_other_feature_is_unaffected_and_lost_is_exported(exit_scene):
    sc, tracks = exit_scene
    err = _errors(sc, tracks["box"], "box")
    assert np.median(err) <= 1.0
    ts = TrackSet(fps=30.0, width=W, height=H, homographies=sc.truth.camera, features=dict(tracks))
    frames = ts.to_json()["features"]["ball"]["frames"]
    assert [f["lost"] for f in frames] == tracks["ball"].lost.tolist()


def test_a_feature_left_behind_an_occluder_is_found_where_it_came_out(grow_scene):
    sc, tracks = grow_scene
    ft = tracks["ball"]
    vis = sc.truth.visible["ball"]
    err = _errors(sc, ft, "ball")
    assert vis.min() < 0.5 and not ft.lost.any()
    assert err[vis >= 0.99].max() <= 3.0, "back on the ball once it is out from behind the box"
    assert np.median(err[vis < 0.5]) <= 3.0, "and interpolated through the occlusion"


def test_a_box_growing_threefold_as_it_turns_is_followed(grow_scene):
    """Issue 13, item 1 on synthetic truth: no bound holds the scale back; s and theta follow the
    box to three times its size through H.264, and it is never taken for occluded."""
    sc, tracks = grow_scene
    ft = tracks["box"]
    err = _errors(sc, ft, "box")
    assert np.median(err) <= 1.0 and err.max() <= 3.0, (np.median(err), err.max())
    np.testing.assert_allclose(ft.lcat[:, 0], sc.truth.scale["box"], rtol=0.03)
    assert np.abs(ft.lcat[:, 1] - sc.truth.angle["box"]).max() <= 0.05
    assert sc.truth.scale["box"][-1] > 2.9 and not ft.occluded.any() and not ft.lost.any()


def test_an_occlusion_nothing_brackets_is_lost_once_it_drifts_off():
    from mcflow.vision.interpolate import unbracketed_lost

    b = lambda s: np.array([c == "1" for c in s])   # noqa: E731
    # F is frame 5. Before F, 0-2 open to the start; 7-8 bracketed; 11-15 open to the end, off from 12.
    occ, lost = b("1110000110011111"), b("0000000000000000")
    off = b("1111111111011111")
    o, l_ = unbracketed_lost(occ, lost, 5, 3, off)
    # 11-13 are the 3 kept next to their start; 14-15 are off: lost. 0-2: all within 3 of the run's
    # start (frame 2): kept. 7-8 bracketed: kept whatever the colours say.
    np.testing.assert_array_equal(o, b("1110000110011100"))
    np.testing.assert_array_equal(l_, b("0000000000000011"))
    o, l_ = unbracketed_lost(occ, lost, 5, 3, b("0000000000000000"))
    np.testing.assert_array_equal(o, occ)                     # still on the feature's colours: occluded
    occ, lost = b("1111100000111110"), b("0000000000000001")
    o, l_ = unbracketed_lost(occ, lost, 6, 2, b("0110000000000100"))
    np.testing.assert_array_equal(o, b("0001100000111000"))   # 0-4 off at 2 (past the 2 next to F): 0-2 lost
    np.testing.assert_array_equal(l_, b("1110000000000111"))  # 10-14 runs into a lost frame, off from 13


def test_interpolation_never_spans_a_lost_frame():
    q = np.stack([np.zeros(8), np.zeros(8), np.arange(8.0) * 10, np.zeros(8)], axis=1)
    occ = np.array([0, 1, 0, 1, 1, 0, 1, 0], bool)
    lost = np.array([0, 0, 0, 0, 1, 0, 0, 0], bool)
    base = q.copy()
    base[[1, 3, 6], 2] = -1.0
    got = interpolate_occluded(base, occ & ~lost, lost)
    assert got[1, 2] == pytest.approx(10.0) and got[6, 2] == pytest.approx(60.0)
    assert got[3, 2] == -1.0, "row 3's run meets the lost row 4: left as the filter had it"


def test_feature_track_lost_defaults_and_is_checked():
    n = 5
    ft = FeatureTrack("a", 0, np.zeros((3, 2), np.float32), np.tile([1.0, 0, 0, 0], (n, 1)), np.ones(n),
                      np.zeros(n), np.zeros(n, bool))
    assert ft.lost.dtype == bool and ft.lost.shape == (n,) and not ft.lost.any()
    with pytest.raises(ValueError, match="lost must be"):
        FeatureTrack("a", 0, ft.contour_ref, ft.lcat, ft.confidence, ft.error, ft.occluded, lost=np.zeros(3, bool))
