"""Physics of the three scene kinds: bounces, simple harmonic motion, crossing with occlusion."""

from __future__ import annotations

import numpy as np
import pytest

from mcflow.synth import CAMERAS, make_scene


@pytest.mark.parametrize("restitution", [0.8, 0.6])
def test_bounce_instants_touch_the_floor_and_reverse_velocity(restitution):
    scene = make_scene("bounce", restitution=restitution, seed=2)
    truth, p = scene.truth, scene.params
    bounces = truth.bounces["ball"]
    if restitution == 0.8:
        assert 3 <= len(bounces) <= 6  # "a few bounces" in 3 s
    else:
        assert len(bounces) >= 2
    assert all(0 < a < b <= scene.frames - 1 for a, b in zip(bounces, bounces[1:]))
    assert bounces[0] != round(bounces[0])  # sub-frame, not snapped to frames
    rest_y = p["floor_y"] - truth.radius["ball"]
    for k, b in enumerate(bounces):
        y = scene.pose("ball", np.array([b - 0.02, b, b + 0.02]))[:, 1]
        assert y[1] == pytest.approx(rest_y, abs=1e-6)
        v_in, v_out = (y[1] - y[0]) / 0.02, (y[2] - y[1]) / 0.02
        assert v_in > 0  # comes down onto the floor
        if k == len(bounces) - 1 and v_out == 0.0:
            # The settling contact: the ball stays on the floor from then on.
            later = scene.pose("ball", np.linspace(b, scene.frames - 1, 50))[:, 1]
            assert np.all(later == rest_y)
            continue
        assert v_out < 0  # and goes back up
        assert -v_out / v_in == pytest.approx(restitution, rel=0.02)


def test_ball_never_penetrates_the_floor():
    scene = make_scene("bounce")
    rest_y = scene.params["floor_y"] - scene.truth.radius["ball"]
    t = np.linspace(0, scene.frames - 1, 20001)
    assert scene.pose("ball", t)[:, 1].max() <= rest_y + 1e-9
    assert scene.truth.center_ref["ball"][:, 1].max() <= rest_y + 1e-9
    # Rendered: no ball pixel centre lies below the floor line (static camera: image = reference).
    floor_row = scene.params["floor_y"]
    for t in range(scene.frames):
        lowest = np.nonzero(scene.mask(t) == 1)[0].max()
        assert lowest <= floor_row
        assert abs(lowest - (scene.truth.center["ball"][t, 1] + scene.truth.radius["ball"])) < 1.0


def test_successive_peak_heights_shrink_by_restitution_squared():
    scene = make_scene("bounce", frames=150, seed=4)
    e = scene.params["restitution"]
    rest_y = scene.params["floor_y"] - scene.truth.radius["ball"]
    b = scene.truth.bounces["ball"]
    assert len(b) >= 4
    heights = []
    for t0, t1 in zip(b, b[1:]):
        y = scene.pose("ball", np.linspace(t0, t1, 4001))[:, 1]
        heights.append(rest_y - y.min())
    ratios = np.array(heights[1:]) / np.array(heights[:-1])
    np.testing.assert_allclose(ratios, e**2, rtol=1e-3)
    # Flight durations shrink by e.
    gaps = np.diff(b)
    np.testing.assert_allclose(gaps[1:] / gaps[:-1], e, rtol=1e-9)


def test_bounce_comes_to_rest_and_rolls():
    scene = make_scene("bounce", frames=400)
    rest_y = scene.params["floor_y"] - scene.truth.radius["ball"]
    y = scene.truth.center_ref["ball"][:, 1]
    assert np.all(y[-30:] == rest_y)
    b = scene.truth.bounces["ball"]
    assert len(b) < 30 and np.all(np.diff(b) > 0)
    # Rolling without slipping: angle advances by distance / radius.
    x = scene.truth.center_ref["ball"][:, 0]
    np.testing.assert_allclose(scene.truth.angle["ball"], (x - x[0]) / scene.truth.radius["ball"], rtol=1e-9)


def test_bounce_depends_on_fps_only_through_sampling():
    slow, fast = make_scene("bounce", fps=30.0, frames=90), make_scene("bounce", fps=60.0, frames=179)
    np.testing.assert_allclose(np.array(fast.truth.bounces["ball"]) / 2, slow.truth.bounces["ball"], rtol=1e-12)
    np.testing.assert_allclose(fast.truth.center_ref["ball"][::2], slow.truth.center_ref["ball"], atol=1e-9)


@pytest.mark.parametrize("camera", CAMERAS)
def test_pendulum_is_simple_harmonic_without_bounces(camera):
    scene = make_scene("pendulum", camera=camera, seed=7)
    truth, p = scene.truth, scene.params
    assert truth.bounces == {"bob": ()}
    c = truth.center_ref["bob"]
    px, py = p["pivot"]
    np.testing.assert_allclose(np.hypot(c[:, 0] - px, c[:, 1] - py), p["length"], rtol=1e-12)
    t = np.arange(scene.frames) / scene.fps
    w = 2 * np.pi / p["period"]
    basis = np.c_[np.sin(w * t), np.cos(w * t), np.ones_like(t)]
    # The swing angle is exactly sinusoidal ...
    phi = np.arcsin((c[:, 0] - px) / p["length"])
    coef, *_ = np.linalg.lstsq(basis, phi, rcond=None)
    assert np.abs(basis @ coef - phi).max() < 1e-9
    assert coef[0] == pytest.approx(p["amplitude"], rel=1e-9)
    # ... and x is sinusoidal to within the small sin(A sin) distortion.
    coef_x, *_ = np.linalg.lstsq(basis, c[:, 0], rcond=None)
    resid = np.sqrt(np.mean((basis @ coef_x - c[:, 0]) ** 2))
    assert resid < 0.02 * abs(coef_x[0])
    # The bob turns with the string.
    np.testing.assert_allclose(truth.angle["bob"], -phi, atol=1e-9)
    assert truth.visible["bob"].min() == 1.0
    assert truth.depth == {"bob": 0}


def test_pendulum_turns_are_smooth_not_collisions():
    """At the ends of the swing velocity passes smoothly through zero (a G1 turn): a second-order
    predictor from the previous three frames stays within a pixel, while it misses a bounce by tens."""
    scene = make_scene("pendulum")
    x = scene.truth.center_ref["bob"]
    pred = 3 * x[2:-1] - 3 * x[1:-2] + x[:-3]
    err = np.linalg.norm(pred - x[3:], axis=1)
    bounce = make_scene("bounce")
    y = bounce.truth.center_ref["ball"]
    berr = np.linalg.norm(3 * y[2:-1] - 3 * y[1:-2] + y[:-3] - y[3:], axis=1)
    assert err.max() < 1.0 and berr.max() > 20 * err.max()


@pytest.mark.parametrize("camera", CAMERAS)
def test_crossing_occludes_the_back_feature(camera):
    scene = make_scene("crossing", camera=camera)
    truth = scene.truth
    assert truth.features == ("ball", "box")
    assert truth.depth == {"ball": 1, "box": 0}
    assert truth.bounces == {"ball": (), "box": ()}
    back, front = truth.visible["ball"], truth.visible["box"]
    assert np.all(front == 1.0)
    hidden = np.nonzero(back < 0.7)[0]
    assert 4 <= len(hidden) <= 30
    # One contiguous stretch around mid-clip.
    assert np.all(np.diff(hidden) == 1) and hidden[0] < scene.frames / 2 < hidden[-1]
    assert back[0] == 1.0 and back[-1] == 1.0
    # Paths cross: x order swaps between the first and the last frame.
    c = truth.center_ref
    assert (c["ball"][0, 0] - c["box"][0, 0]) * (c["ball"][-1, 0] - c["box"][-1, 0]) < 0
    # Where hidden, the front feature's pixels take its place in the label image.
    t = int(hidden[len(hidden) // 2])
    labels = scene.mask(t)
    assert (labels == 2).sum() > 0 and (labels == 1).sum() < 0.7 * (scene.mask(0) == 1).sum()


def test_crossing_is_tied_to_clip_length():
    short = make_scene("crossing", frames=31)
    long = make_scene("crossing", frames=121)
    np.testing.assert_allclose(short.truth.center_ref["box"][15], long.truth.center_ref["box"][60], atol=1e-9)
    assert short.truth.visible["ball"].min() < 0.7
