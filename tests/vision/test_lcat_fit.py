"""Eq. (2) machinery: HS image, bilinear sampling, RANSAC LCAT, LM refinement."""

import numpy as np
import pytest

from mcflow.synth import make_scene
from mcflow.vision.lcat import from_centered, lcat_matrix, lcat_params, to_centered
from mcflow.vision.lcat_fit import FeatureModel, hs_image, levenberg_marquardt, ransac_lcat, sample


def test_centered_parameters_round_trip():
    p = np.array([1.3, 2.0, -40.0, 12.0])
    c = np.array([300.0, 200.0])
    q = to_centered(p, c)
    assert np.allclose(from_centered(q, c), p)
    # cx, cy is where the centre goes
    m = lcat_matrix(*p)
    assert np.allclose(q[2:], (m @ [*c, 1.0])[:2])
    assert np.isclose(q[0], np.log(1.3))


def test_hs_image_ignores_a_lighting_gain_and_is_circular():
    rgb = make_scene("crossing", width=160, height=90, frames=2).frame(0)
    a = hs_image(rgb, 0.0)
    b = hs_image((rgb * 0.7).round().astype(np.uint8), 0.0)
    bright = rgb.max(axis=2) > 60
    assert np.median(np.abs(a - b)[bright]) < 0.02
    red = hs_image(np.array([[[255, 0, 0]]], np.uint8), 0.0)[0, 0]
    assert np.allclose(red, [1.0, 0.0], atol=0.04)
    grey = hs_image(np.array([[[120, 120, 120]]], np.uint8), 0.0)[0, 0]
    assert np.allclose(grey, 0.0)


def test_sample_is_bilinear_with_exact_derivatives_and_skips_outside():
    yy, xx = np.mgrid[0:20, 0:30].astype(np.float32)
    img = np.dstack([2 * xx + 3 * yy, xx * 0 + 5]).astype(np.float32)
    pts = np.array([[3.25, 4.5], [10.0, 10.0], [-1.0, 2.0], [29.5, 3.0], [7.5, 3.25]])
    vals, valid, gx, gy = sample(img[2:, 1:], pts, origin=(1, 2), grad=True)
    assert valid.tolist() == [True, True, False, False, True]
    assert np.allclose(vals[valid, 0], 2 * pts[valid, 0] + 3 * pts[valid, 1])
    assert np.allclose(gx[valid, 0], 2) and np.allclose(gy[valid, 0], 3)
    assert np.all(vals[~valid] == 0)


def test_ransac_recovers_an_lcat_despite_outliers():
    rng = np.random.default_rng(1)
    src = rng.uniform(0, 100, (40, 2))
    m = lcat_matrix(1.1, 0.3, 12.0, -7.0)
    dst = (src @ m[:2, :2].T + m[:2, 2]) + rng.normal(0, 0.2, (40, 2))
    dst[:10] += rng.uniform(20, 60, (10, 2))
    est, inl = ransac_lcat(src, dst, threshold=2.0)
    assert inl[10:].all() and not inl[:10].any()
    assert np.allclose(lcat_params(est), (1.1, 0.3, 12.0, -7.0), atol=[0.01, 0.01, 0.5, 0.5])
    assert ransac_lcat(src[:2], dst[:2])[0] is None


def test_levenberg_marquardt_is_robust_to_outlying_residuals():
    rng = np.random.default_rng(2)
    x = rng.uniform(-1, 1, (200, 4))
    truth = np.array([0.2, -0.1, 3.0, 1.5])
    y = x @ truth
    y[:30] += 50.0          # gross outliers

    def fun(q):
        return (x @ q - y) / 0.1, x / 0.1

    q = levenberg_marquardt(fun, np.zeros(4), max_iter=30)
    assert np.allclose(q, truth, atol=1e-3)


@pytest.mark.parametrize("camera", ["static", "panzoom"])
def test_refine_recovers_the_box_pose_from_a_perturbed_start(camera):
    sc = make_scene("crossing", width=320, height=180, frames=30, camera=camera, lighting=0.3, noise=2.0)
    tr, name, t = sc.truth, "box", 6
    h0, ht = tr.camera[0], tr.camera[t]
    mask = sc.mask(0) == tr.features.index(name) + 1
    ys, xs = np.nonzero(mask)
    pts_img = np.stack([xs, ys], 1)[::3].astype(np.float64)
    hs0 = hs_image(sc.frame(0))
    vals = hs0[pts_img[:, 1].astype(int), pts_img[:, 0].astype(int)]
    pts_ref = pts_img @ h0[:2, :2].T + h0[:2, 2]
    center = pts_ref.mean(axis=0)
    model = FeatureModel(pts_ref, vals, center, e_occ=0.5)
    q_true = to_centered(tr.lcat[name][t], center)
    hs_t = hs_image(sc.frame(t))
    q = model.refine(q_true + [0.03, 0.05, 2.0, -1.5], hs_t, (0, 0), np.linalg.inv(ht))
    assert np.abs(q[2:] - q_true[2:]).max() < 0.25
    assert abs(q[1] - q_true[1]) < 0.01 and abs(q[0] - q_true[0]) < 0.01
    e_true, inside = model.energy(q, hs_t, (0, 0), np.linalg.inv(ht))
    e_off, _ = model.energy(q_true + [0, 0, 6.0, 0], hs_t, (0, 0), np.linalg.inv(ht))
    assert inside == 1.0 and e_true < 0.2 * e_off
