"""Occlusion evidence (Sec. 3.2) on synthetic truth: the crossing scene's box hides the ball."""

from __future__ import annotations

from fractions import Fraction

import cv2
import numpy as np
import pytest

from mcflow.depth import depth_order
from mcflow.io import VideoWriter, open_frames
from mcflow.synth import make_scene
from mcflow.vision.lcat_fit import hs_image
from mcflow.vision.occlusion import occluded_points, occluder_of, occlusion_evidence
from mcflow.vision.polygons import largest_contour, shrink_wrap, simplify_contour
from mcflow.vision.tracks import FeatureTrack
from tests.vision.sources import Progress, Source


def true_tracks(scene, contours: str = "mask", only=None) -> dict[str, FeatureTrack]:
    """FeatureTracks carrying the scene's exact LCATs; frame-0 contours from the truth mask or
    from the shrink-wrapped user outlines (frame 0 image = reference coordinates)."""
    truth, img, labels = scene.truth, scene.frame(0), scene.mask(0)
    out = {}
    for k, name in enumerate(truth.features):
        if only is not None and name not in only:
            continue
        if contours == "mask":
            c = simplify_contour(largest_contour(labels == k + 1))
        else:
            c = shrink_wrap(img, scene.outlines[name])
        n = scene.frames
        out[name] = FeatureTrack(name, 0, c.astype(np.float32), np.array(truth.lcat[name]), np.ones(n),
                                 np.zeros(n), np.zeros(n, bool))
    return out


def hidden_frames(scene, name="ball", below=0.85) -> int:
    return int((scene.truth.visible[name] < below).sum())


# ---------------------------------------------------------------------- pieces
def test_hs_image_is_circular_in_hue():
    px = np.array([[[255, 0, 0], [255, 0, 4], [255, 4, 0], [0, 255, 255], [128, 128, 128], [255, 255, 255]]],
                  np.uint8)
    hs = hs_image(px, 0.0)
    assert hs.shape == (1, 6, 2) and hs.dtype == np.float32
    full = 255 / (255 + 8.0)  # saturation of a pure hue, under hs_image's small value floor
    np.testing.assert_allclose(hs[0, 0], [full, 0.0], atol=1e-5)                # red: hue 0
    np.testing.assert_allclose(hs[0, 3], [-full, 0.0], atol=1e-5)               # cyan: hue 180
    np.testing.assert_allclose(hs[0, 4:], 0.0, atol=1e-6)                       # greys: S 0
    # Hue 359 and hue 1 are neighbours on the circle, not 358 degrees apart.
    assert np.linalg.norm(hs[0, 1] - hs[0, 2]) < 0.04
    assert np.linalg.norm(hs[0, 0] - hs[0, 3]) == pytest.approx(2 * full, abs=1e-5)
    # Saturation and hue ignore a global gain (a lighting ramp).
    img = np.random.default_rng(0).integers(40, 200, (8, 8, 3), dtype=np.uint8)
    dim = (img.astype(np.float32) * 0.7).round().astype(np.uint8)
    assert np.abs(hs_image(img, 0.0) - hs_image(dim, 0.0)).max() < 0.05


def test_occluded_points_threshold_and_nan():
    ref = np.array([[0.5, 0.0], [0.5, 0.0], [0.5, 0.0], [0.5, 0.0]], np.float32)
    cur = np.array([[0.52, 0.01], [-0.5, 0.0], [np.nan, np.nan], [0.5, 0.3]], np.float32)
    np.testing.assert_array_equal(occluded_points(ref, cur, 0.2), [False, True, False, True])
    np.testing.assert_array_equal(occluded_points(ref, cur, 0.5), [False, True, False, False])
    # Several reference samples per point: the nearest counts (NaN ones are ignored).
    refs = np.stack([ref, np.array([[0.5, 0.0], [-0.45, 0.0], [0.5, 0.0], [np.nan, np.nan]], np.float32)])
    np.testing.assert_array_equal(occluded_points(refs, cur, 0.2), [False, False, False, True])


def test_occluder_of_is_the_only_containing_contour():
    a = np.array([[0, 0], [40, 0], [40, 40], [0, 40]], np.float32)
    b = a + 30                                        # overlaps a in [30, 40]^2
    c = a + np.array([100, 0], np.float32)
    contours = {"a": a, "b": b, "c": c, "me": a.copy()}
    inside_a = np.array([[5, 5], [10, 20], [20, 10]], np.float64)
    assert occluder_of(inside_a, contours, exclude="me") == "a"
    assert occluder_of(inside_a, {k: v for k, v in contours.items() if k != "a"}, exclude="me") is None
    assert occluder_of(np.array([[35, 35], [36, 38]]), contours, exclude="me") is None  # in a and b: ambiguous
    assert occluder_of(np.array([[500, 500]]), contours, exclude="me") is None         # untracked occluder
    assert occluder_of(np.zeros((0, 2)), contours, exclude="me") is None
    # "Most of" the points: 3 of 4 inside c is enough, 1 of 4 is not.
    mostly_c = np.array([[110, 10], [120, 20], [130, 30], [300, 300]])
    assert occluder_of(mostly_c, contours, exclude="me") == "c"
    assert occluder_of(mostly_c[[0, 3, 3, 3]], contours, exclude="me") is None
    # Never its own occluder.
    assert occluder_of(inside_a, {"me": a}, exclude="me") is None


# ---------------------------------------------------------------------- evidence on synthetic truth
@pytest.mark.parametrize("camera, contours", [("static", "mask"), ("panzoom", "wrapped")])
def test_crossing_box_occludes_ball(camera, contours):
    scene = make_scene("crossing", camera=camera, noise=2.0, lighting=0.3)
    assert scene.truth.depth == {"ball": 1, "box": 0}
    src, bar = Source(scene), Progress()
    ev = occlusion_evidence(src, scene.truth.camera, true_tracks(scene, contours), progress=bar)
    assert src.calls == scene.frames                          # one streaming pass
    assert bar.totals == [scene.frames] and sum(bar.ticks[:-1]) == scene.frames and bar.ticks[-1] == "closed"
    hidden = hidden_frames(scene)
    assert hidden >= 8
    assert abs(ev.get(("box", "ball"), 0) - hidden) <= 3, (ev, hidden)
    assert ev.get(("ball", "box"), 0) <= 1, ev
    codes, g, removed = depth_order(ev, scene.truth.features)
    assert codes == {"box": 0, "ball": 1} and removed == []
    assert g.edges["box", "ball"]["weight"] == ev[("box", "ball")]


def test_crossing_through_h264(tmp_path):
    scene = make_scene("crossing", camera="pan", noise=2.0, lighting=0.3, frames=72)
    path = tmp_path / "crossing.mp4"
    with VideoWriter(path, scene.width, scene.height, Fraction(30)) as vw:
        for t in range(scene.frames):
            vw.write(scene.frame(t))
    with open_frames(path) as reader:
        ev = occlusion_evidence(Source(reader), scene.truth.camera, true_tracks(scene, "wrapped"))
    hidden = hidden_frames(scene)
    assert abs(ev.get(("box", "ball"), 0) - hidden) <= 3, (ev, hidden)
    assert ev.get(("ball", "box"), 0) <= 1, ev
    assert depth_order(ev, scene.truth.features)[0] == {"box": 0, "ball": 1}


def test_tracking_jitter_is_not_occlusion():
    # A tracker a pixel off on the finely textured box must not make the ball look in front.
    scene = make_scene("crossing", camera="panzoom", noise=2.0, lighting=0.3, seed=1)
    rng = np.random.default_rng(5)
    tracks = {}
    for name, tr in true_tracks(scene, "wrapped").items():
        lcat = np.array(tr.lcat)
        lcat[1:, 2:] += rng.normal(0.0, 1.0, (len(lcat) - 1, 2))
        lcat[1:, 1] += rng.normal(0.0, 0.005, len(lcat) - 1)
        tracks[name] = FeatureTrack(name, 0, tr.contour_ref, lcat, tr.confidence, tr.error, tr.occluded)
    ev = occlusion_evidence(Source(scene), scene.truth.camera, tracks)
    assert ev.get(("box", "ball"), 0) >= hidden_frames(scene) - 4, ev
    assert ("ball", "box") not in ev, ev
    assert depth_order(ev, scene.truth.features)[0] == {"box": 0, "ball": 1}


def test_no_occlusion_no_evidence():
    scene = make_scene("bounce", camera="pan", noise=2.0, lighting=0.3, frames=48)
    assert occlusion_evidence(Source(scene), scene.truth.camera, true_tracks(scene)) == {}


def test_untracked_occluder_gives_no_edge():
    scene = make_scene("crossing", noise=2.0)
    tracks = true_tracks(scene, only={"ball"})
    assert occlusion_evidence(Source(scene), scene.truth.camera, tracks) == {}


def test_fixed_threshold_and_min_fraction():
    scene = make_scene("crossing", noise=2.0)
    tracks = true_tracks(scene)
    loose = occlusion_evidence(Source(scene), scene.truth.camera, tracks, threshold=0.15, min_fraction=0.05)
    strict = occlusion_evidence(Source(scene), scene.truth.camera, tracks, threshold=0.15, min_fraction=0.6)
    # Needing 60 % of the points hidden keeps only the deepest frames of the occlusion.
    assert loose[("box", "ball")] > strict.get(("box", "ball"), 0) >= 1
    assert int((scene.truth.visible["ball"] < 0.4).sum()) - 2 <= strict[("box", "ball")] \
        <= int((scene.truth.visible["ball"] < 0.4).sum()) + 2


def test_contract_mismatch_is_an_error():
    scene = make_scene("crossing", frames=10)
    tracks = true_tracks(scene)
    with pytest.raises(ValueError, match="9 homographies for 10 frames"):
        occlusion_evidence(Source(scene), scene.truth.camera[:9], tracks)
    short = {n: FeatureTrack(n, 0, t.contour_ref, t.lcat[:5], t.confidence[:5], t.error[:5], t.occluded[:5])
             for n, t in tracks.items()}
    with pytest.raises(ValueError, match="track 'ball' has 5 frames but the clip has 10"):
        occlusion_evidence(Source(scene), scene.truth.camera, short)


def test_feature_leaving_the_frame_is_not_an_occlusion():
    # Shift the box's truth far outside the image for half the clip: out of view is not evidence.
    scene = make_scene("crossing", noise=2.0, frames=40)
    tracks = true_tracks(scene)
    box = tracks["box"]
    lcat = np.array(box.lcat)
    lcat[20:, 2] += 2000.0
    tracks["box"] = FeatureTrack("box", 0, box.contour_ref, lcat, box.confidence, box.error, box.occluded)
    assert ("ball", "box") not in occlusion_evidence(Source(scene), scene.truth.camera, tracks)


def test_grid_samples_are_inside_the_contour():
    from mcflow.vision.occlusion import _interior_grid

    disc = np.stack([np.cos(np.linspace(0, 2 * np.pi, 40, endpoint=False)),
                     np.sin(np.linspace(0, 2 * np.pi, 40, endpoint=False))], 1) * 30 + 100
    g = _interior_grid(disc)
    assert 200 <= len(g) <= 400
    assert np.hypot(*(g - 100).T).max() < 28.5  # kept off the edge
    assert cv2.pointPolygonTest(disc.astype(np.float32).reshape(-1, 1, 2), tuple(map(float, g[0])), False) > 0
