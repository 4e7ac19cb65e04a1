"""Camera motion compensation against synthetic ground truth (and a known warp)."""

from __future__ import annotations

from fractions import Fraction

import cv2
import numpy as np
import pytest

from mcflow.io import VideoWriter, open_frames
from mcflow.synth import make_scene
from mcflow.vision.camera import (
    CameraResult,
    estimate_camera,
    pair_homography,
    reprojection_error,
    viewport_montage,
)
from tests.vision.sources import Progress, Source

W, H, T = 320, 180, 36


def scene(camera, seed=0, kind="crossing", frames=T):
    return make_scene(kind, width=W, height=H, frames=frames, camera=camera, lighting=0.3, noise=2.0, seed=seed)


def moving_masks(sc):
    k = np.ones((7, 7), np.uint8)
    return [cv2.dilate((sc.mask(t) > 0).astype(np.uint8), k) > 0 for t in range(len(sc))]


def grid_errors(res: CameraResult, truth: np.ndarray) -> np.ndarray:
    return np.stack([reprojection_error(res.homographies[t], truth[t], W, H) for t in range(len(truth))])


def test_known_homography_recovered():
    img = scene("static", seed=4).frame(0)
    # A mild projective warp: zoom, roll, shift and some keystone.
    g = np.array([[1.03, -0.04, 6.5], [0.035, 0.99, -4.25], [4e-5, -3e-5, 1.0]])
    warped = cv2.warpPerspective(img, g, (W, H), flags=cv2.INTER_CUBIC, borderMode=cv2.BORDER_REFLECT)
    h, n, rms = pair_homography(img, warped)
    assert n >= 100
    assert rms < 0.3
    err = reprojection_error(h, np.linalg.inv(g), W, H)  # cur (warped) -> prev (img)
    assert err.max() <= 0.2, err.max()


def test_pan_through_h264_within_half_pixel(tmp_path):
    sc = scene("pan", seed=1)
    path = tmp_path / "pan.mp4"
    with VideoWriter(path, W, H, Fraction(30)) as w:
        for t in range(T):
            w.write(sc.frame(t))
    reader = open_frames(path)
    masks = moving_masks(sc)
    src = Source(reader, len(reader))
    with_ex = grid_errors(estimate_camera(src, exclude=masks.__getitem__), sc.truth.camera)
    without = grid_errors(estimate_camera(Source(reader, len(reader))), sc.truth.camera)
    reader.close()
    for err in (with_ex, without):
        assert np.median(err) <= 0.5
        assert np.percentile(err, 95) <= 1.0


def test_panzoom_within_half_pixel_and_keyframes_limit_drift():
    sc = scene("panzoom", seed=2, kind="bounce")
    frames = [sc.frame(t) for t in range(T)]
    res = estimate_camera(Source(frames))
    err = grid_errors(res, sc.truth.camera)
    assert np.median(err) <= 0.5
    assert np.percentile(err, 95) <= 1.0
    assert res.inliers[0] == 0 and res.rms[0] == 0.0
    assert (res.inliers[1:] >= 50).all()
    assert (res.rms[1:] > 0).all() and (res.rms[1:] < 0.5).all()
    chained = grid_errors(estimate_camera(Source(frames), keyframes=False), sc.truth.camera)
    assert np.median(err[-5:]) <= np.median(chained[-5:]) + 0.05


def test_static_camera_is_identity():
    sc = scene("static", seed=3)
    res = estimate_camera(Source([sc.frame(t) for t in range(20)]))
    err = np.stack([reprojection_error(h, np.eye(3), W, H) for h in res.homographies])
    assert err.max() <= 0.1
    assert res.homographies.shape == (20, 3, 3) and res.homographies.dtype == np.float64


def test_reference_frame_rebases_and_progress_reports():
    sc = scene("pan", seed=5, frames=16)
    frames = [sc.frame(t) for t in range(16)]
    bar = Progress()
    res = estimate_camera(Source(frames), reference=8, progress=bar)
    assert bar.totals == [16] and bar.ticks[-1] == "closed" and sum(bar.ticks[:-1]) == 16
    assert res.reference == 8
    np.testing.assert_allclose(res.homographies[8], np.eye(3), atol=1e-12)
    truth = np.linalg.inv(sc.truth.camera[8]) @ sc.truth.camera
    err = grid_errors(res, truth[:16])
    assert np.median(err) <= 0.5


def test_one_frame_clip_is_identity():
    res = estimate_camera(Source([scene("pan").frame(0)]))
    assert res.homographies.shape == (1, 3, 3)
    np.testing.assert_array_equal(res.homographies[0], np.eye(3))
    assert res.rms.tolist() == [0.0] and res.inliers.tolist() == [0]


def test_flat_frames_degenerate_to_identity():
    grey = np.full((H, W, 3), 128, np.uint8)
    h, n, rms = pair_homography(grey, grey.copy())
    np.testing.assert_array_equal(h, np.eye(3))
    assert n == 0 and rms == 0.0
    res = estimate_camera(Source([grey] * 4))
    np.testing.assert_array_equal(res.homographies, np.tile(np.eye(3), (4, 1, 1)))
    assert (res.inliers == 0).all()


def test_exclude_mask_must_match_frame():
    frames = [scene("static").frame(t) for t in range(2)]
    with pytest.raises(ValueError, match="exclude mask"):
        estimate_camera(Source(frames), exclude=lambda t: np.zeros((10, 10), bool))


def test_montage_canvas_and_yellow_outlines():
    static = [scene("static").frame(0)] * 3
    img = viewport_montage(Source(static), np.tile(np.eye(3), (3, 1, 1)), every=1)
    assert img.shape == (H, W, 3) and img.dtype == np.uint8
    yellow = np.all(img == (255, 255, 0), axis=2)
    assert yellow[0].mean() > 0.9 and yellow[:, -1].mean() > 0.9 and yellow[H // 2, 5:-5].sum() == 0

    sc = scene("pan", frames=21)
    hom = sc.truth.camera[:21]
    img = viewport_montage(Source([sc.frame(t) for t in range(21)]), hom, every=10)
    xs = [h[0, 2] for h in hom[::10]]  # a pan: x offsets of the viewports (nearly pure shifts)
    assert abs(img.shape[1] - (W + max(xs) - min(xs))) <= 3
    yellow = np.all(img == (255, 255, 0), axis=2)
    cols = np.flatnonzero(yellow[img.shape[0] // 2])
    assert len(cols) >= 6  # three viewports, two edges each (some 2 px wide)
    small = viewport_montage(Source([sc.frame(t) for t in range(21)]), hom, every=10, max_size=200)
    assert max(small.shape[:2]) == 200


def test_a_moving_subject_on_a_bare_wall_is_not_camera_motion():
    """All the texture is on the moving subject (as in pendulum_swing): the camera stays put."""
    rng = np.random.default_rng(4)
    patch = rng.integers(0, 255, (60, 60, 3), dtype=np.uint8)
    frames = []
    for t in range(12):
        img = np.full((180, 320, 3), (205, 190, 165), np.uint8)
        x, y = 40 + 12 * t, 60 + 3 * t
        img[y:y + 60, x:x + 60] = patch
        frames.append(img)
    res = estimate_camera(Source(frames))
    grid = reprojection_error(res.homographies[-1], np.eye(3), 320, 180)
    assert grid.max() < 0.5, grid.max()
