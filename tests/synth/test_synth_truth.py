"""Ground truth agrees with the rendered pixels: centroids, camera, LCAT, visibility, outlines."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from mcflow.synth import CAMERAS, SCENE_KINDS

CASES = [(k, c) for k in SCENE_KINDS for c in CAMERAS]


def _lcat_matrix(s, theta, u, v) -> np.ndarray:
    return np.array([[s * np.cos(theta), -s * np.sin(theta), u], [s * np.sin(theta), s * np.cos(theta), v], [0, 0, 1.0]])


@pytest.mark.parametrize("kind, camera", CASES)
def test_mask_centroid_matches_truth_center(kind, camera, scene_of, mask_centroid):
    scene = scene_of(kind, camera=camera)
    truth = scene.truth
    checked = 0
    for t in range(0, 90, 11):
        labels = scene.mask(t)
        for k, name in enumerate(truth.features):
            if truth.visible[name][t] < 1.0:
                continue
            err = np.abs(mask_centroid(labels, k + 1) - truth.center[name][t])
            assert err.max() < 0.5, (name, t, err)
            checked += 1
    assert checked >= 8


@pytest.mark.parametrize("kind, camera", CASES)
def test_center_ref_is_camera_applied_to_center(kind, camera, scene_of):
    truth = scene_of(kind, camera=camera).truth
    np.testing.assert_array_equal(truth.camera[0], np.eye(3))
    if camera == "static":
        np.testing.assert_array_equal(truth.camera, np.broadcast_to(np.eye(3), truth.camera.shape))
    for name in truth.features:
        c = truth.center[name]
        mapped = np.einsum("tij,tj->ti", truth.camera, np.c_[c, np.ones(len(c))])
        np.testing.assert_allclose(mapped[:, :2], truth.center_ref[name], atol=1e-9)
        np.testing.assert_allclose(mapped[:, 2], 1.0, atol=1e-12)


@pytest.mark.parametrize("kind", SCENE_KINDS)
@pytest.mark.parametrize("camera", ["pan", "panzoom"])
def test_camera_homography_registers_background(kind, camera, scene_of):
    scene = scene_of(kind, camera=camera)
    truth = scene.truth
    f0 = scene.frame(0).astype(np.float64)
    static0 = scene.static_mask(0)
    size = (scene.width, scene.height)
    for t in (25, 50, 70):
        ft = scene.frame(t)
        hom = truth.camera[t]
        assert np.abs(hom - np.eye(3)).max() > 1e-3
        warped = cv2.warpPerspective(ft, hom, size, flags=cv2.INTER_LINEAR).astype(np.float64)
        static_t = cv2.warpPerspective(scene.static_mask(t).astype(np.uint8), hom, size, flags=cv2.INTER_NEAREST)
        valid = cv2.erode((static0 & (static_t > 0)).astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
        assert valid.mean() > 0.5
        registered = np.abs(warped - f0)[valid].mean()
        unregistered = np.abs(ft.astype(np.float64) - f0)[valid].mean()
        assert registered < 1.5, (t, registered)
        assert unregistered > 10 * registered


@pytest.mark.parametrize("kind, camera", [("bounce", "static"), ("pendulum", "pan"), ("crossing", "panzoom")])
def test_lcat_maps_frame0_texture_onto_frame_t(kind, camera, scene_of):
    """Warping frame 0 by H_t^-1 M_t reproduces the feature's texture in frame t; a wrong angle does not."""
    scene = scene_of(kind, camera=camera)
    truth = scene.truth
    f0 = scene.frame(0)
    size = (scene.width, scene.height)
    for k, name in enumerate(truth.features):
        for t in (20, 70):
            if truth.visible[name][t] < 1.0:
                continue
            inside = cv2.erode((scene.mask(t) == k + 1).astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
            ft = scene.frame(t).astype(np.float64)
            s, theta, u, v = truth.lcat[name][t]
            assert s == truth.scale[name][t] and theta == truth.angle[name][t]
            errors = []
            for dtheta in (0.0, 0.3):
                m = _lcat_matrix(s, theta + dtheta, 0.0, 0.0)
                m[:2, 2] = truth.center_ref[name][t] - m[:2, :2] @ truth.center_ref[name][0]
                if dtheta == 0.0:
                    np.testing.assert_allclose(m, _lcat_matrix(s, theta, u, v), atol=1e-9)
                g = np.linalg.inv(truth.camera[t]) @ m
                pred = cv2.warpAffine(f0, g[:2], size, flags=cv2.INTER_LINEAR).astype(np.float64)
                errors.append(np.abs(pred - ft)[inside].mean())
            assert errors[0] < 4.0 and errors[1] > 5 * errors[0], (name, t, errors)


def test_lcat_fields_agree():
    from mcflow.synth import make_scene

    truth = make_scene("crossing", camera="pan").truth
    for name in truth.features:
        lc = truth.lcat[name]
        np.testing.assert_array_equal(lc[:, 0], truth.scale[name])
        np.testing.assert_array_equal(lc[:, 1], truth.angle[name])
        np.testing.assert_array_equal(lc[0], [1.0, 0.0, 0.0, 0.0])
        for t in (0, 30, 89):
            c0, ct = truth.center_ref[name][0], truth.center_ref[name][t]
            np.testing.assert_allclose((_lcat_matrix(*lc[t]) @ np.r_[c0, 1.0])[:2], ct, atol=1e-9)
    # The box grows and turns, the ball shrinks and rolls.
    assert truth.scale["box"][-1] == pytest.approx(1.15) and truth.scale["ball"][-1] == pytest.approx(0.92)
    assert truth.angle["box"][-1] == pytest.approx(-1.2) and truth.angle["ball"][-1] == pytest.approx(1.6)


@pytest.mark.parametrize("kind, camera", CASES)
def test_outlines_contain_the_feature(kind, camera, scene_of):
    scene = scene_of(kind, camera=camera)
    labels = scene.mask(0)
    assert set(scene.outlines) == set(scene.truth.features)
    for k, name in enumerate(scene.truth.features):
        poly = scene.outlines[name]
        assert poly.dtype == np.float32 and poly.ndim == 2 and poly.shape[1] == 2
        assert 12 <= len(poly) <= 24
        ys, xs = np.nonzero(labels == k + 1)
        contour = poly.reshape(-1, 1, 2)
        dist = np.array([cv2.pointPolygonTest(contour, (float(x), float(y)), True) for x, y in zip(xs, ys)])
        assert dist.min() > 1.0
        # A bit larger than the feature, as a hand-drawn outline, not a loose box.
        assert 1.1 < cv2.contourArea(contour) / len(xs) < 2.2
        # Star-shaped about the centre (vertex angles wind once, monotonically): a simple polygon.
        rel = poly - scene.truth.center[name][0]
        turns = np.diff(np.unwrap(np.arctan2(rel[:, 1], rel[:, 0])))
        assert np.all(turns > 0) and turns.sum() < 2 * np.pi


@pytest.mark.parametrize("camera", CAMERAS)
def test_visible_fraction_matches_mask_counts(camera, scene_of):
    scene = scene_of("crossing", camera=camera)
    truth = scene.truth
    full_area = {name: (scene.mask(0) == k + 1).sum() for k, name in enumerate(truth.features)}
    for t in range(30, 60, 3):
        labels = scene.mask(t)
        for k, name in enumerate(truth.features):
            # Expected area: frame-0 pixel count times the square of scale and image zoom.
            zoom = np.sqrt(np.linalg.det(truth.camera[t][:2, :2]))
            expected = full_area[name] * (truth.scale[name][t] / zoom) ** 2
            frac = (labels == k + 1).sum() / expected
            assert abs(frac - truth.visible[name][t]) < 0.03, (name, t, frac, truth.visible[name][t])
