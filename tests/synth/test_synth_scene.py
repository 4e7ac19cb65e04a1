"""Scene construction, frame format, determinism, parameters and export."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

from mcflow.synth import CAMERAS, SCENE_KINDS, Scene, Truth, make_scene


def test_kinds_and_cameras():
    assert SCENE_KINDS == ("bounce", "pendulum", "crossing", "twins", "grow", "exit", "parts")
    assert CAMERAS == ("static", "pan", "panzoom")


@pytest.mark.parametrize("kind", SCENE_KINDS)
def test_frame_format_and_length(kind, scene_of):
    scene = scene_of(kind, camera="panzoom")
    assert isinstance(scene, Scene) and len(scene) == 90 == scene.frames
    for t in (0, 44, 89):
        img = scene.frame(t)
        assert img.dtype == np.uint8 and img.shape == (360, 640, 3)
        assert img.flags.c_contiguous
        lab = scene.mask(t)
        assert lab.dtype == np.uint8 and lab.shape == (360, 640)
        assert set(np.unique(lab)) <= set(range(len(scene.truth.features) + 1))
    with pytest.raises(IndexError):
        scene.frame(90)
    with pytest.raises(IndexError):
        scene.mask(-1)
    with pytest.raises(TypeError):
        scene.frame(1.5)


@pytest.mark.parametrize("kind", SCENE_KINDS)
def test_odd_sizes(kind):
    scene = make_scene(kind, width=321, height=241, frames=20, camera="pan")
    assert scene.frame(19).shape == (241, 321, 3)
    assert scene.mask(7).shape == (241, 321)
    assert scene.truth.center[scene.truth.features[0]].shape == (20, 2)
    front = [n for n in scene.truth.features if scene.truth.depth[n] == 0]
    if kind != "exit":      # nothing hides the front feature (in `exit` it leaves the frame)
        assert [scene.truth.visible[n].min() for n in front] == [1.0]


def test_one_frame_clip():
    for kind in SCENE_KINDS:
        scene = make_scene(kind, frames=1, width=64, height=48)
        assert scene.frame(0).shape == (48, 64, 3)
        name = scene.truth.features[0]
        np.testing.assert_array_equal(scene.truth.lcat[name], [[1.0, 0.0, 0.0, 0.0]])
        assert scene.truth.bounces[name] == ()


def test_determinism_same_params_same_bytes():
    for kind in SCENE_KINDS:
        a = make_scene(kind, seed=3, camera="panzoom", lighting=0.2, noise=3.0)
        b = make_scene(kind, seed=3, camera="panzoom", lighting=0.2, noise=3.0)
        for t in (0, 17, 89):
            assert a.frame(t).tobytes() == b.frame(t).tobytes()
            assert a.mask(t).tobytes() == b.mask(t).tobytes()
        # Re-rendering a frame (in another order) gives the same bytes too.
        assert a.frame(17).tobytes() == b.frame(17).tobytes()
        assert a.params == b.params


def test_params_regenerate_the_scene():
    a = make_scene("bounce", seed=11, camera="pan", noise=2.0, restitution=0.7)
    params = json.loads(json.dumps(a.params))
    b = make_scene(**params)
    assert b.params == a.params
    assert a.frame(40).tobytes() == b.frame(40).tobytes()
    assert a.params["restitution"] == 0.7


def test_different_seed_different_frames():
    for kind in SCENE_KINDS:
        a, b = make_scene(kind, seed=0), make_scene(kind, seed=1)
        diff = np.abs(a.frame(10).astype(int) - b.frame(10).astype(int)).mean()
        assert diff > 10.0


def test_noise_is_gaussian_and_seeded_per_frame():
    clean = make_scene("crossing", seed=5)
    noisy = make_scene("crossing", seed=5, noise=4.0)
    d10 = noisy.frame(10).astype(float) - clean.frame(10).astype(float)
    d11 = noisy.frame(11).astype(float) - clean.frame(11).astype(float)
    assert abs(d10.std() - 4.0) < 0.25 and abs(d10.mean()) < 0.1
    # Independent draws per frame, but the same draw for the same (seed, t).
    assert abs(np.corrcoef(d10.ravel(), d11.ravel())[0, 1]) < 0.02
    again = make_scene("crossing", seed=5, noise=4.0).frame(10).astype(float) - clean.frame(10).astype(float)
    np.testing.assert_array_equal(d10, again)
    other = make_scene("crossing", seed=6, noise=4.0)
    d_other = other.frame(10).astype(float) - make_scene("crossing", seed=6).frame(10).astype(float)
    assert abs(np.corrcoef(d10.ravel(), d_other.ravel())[0, 1]) < 0.02


def test_lighting_ramp_scales_luminance_keeps_hue_and_saturation():
    import cv2

    lit = make_scene("bounce", lighting=0.3)
    flat = make_scene("bounce")
    np.testing.assert_allclose(lit.truth.gain[[0, -1]], [1.0, 0.7])
    assert np.all(np.diff(lit.truth.gain) <= 0)
    assert lit.frame(0).tobytes() == flat.frame(0).tobytes()
    a, b = lit.frame(89).astype(float), flat.frame(89).astype(float)
    assert abs(a.mean() / b.mean() - 0.7) < 0.01
    ball = cv2.erode((flat.mask(89) == 1).astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    hsv_a = cv2.cvtColor(lit.frame(89), cv2.COLOR_RGB2HSV_FULL).astype(float)[ball]
    hsv_b = cv2.cvtColor(flat.frame(89), cv2.COLOR_RGB2HSV_FULL).astype(float)[ball]
    dh = np.abs((hsv_a[:, 0] - hsv_b[:, 0] + 128) % 256 - 128)
    assert dh.mean() < 1.5 and np.abs(hsv_a[:, 1] - hsv_b[:, 1]).mean() < 2.0
    assert abs(hsv_a[:, 2].mean() / hsv_b[:, 2].mean() - 0.7) < 0.01


def test_plate_is_frame_without_features():
    scene = make_scene("pendulum", camera="pan", noise=2.0, lighting=0.1)
    for t in (0, 30):
        img, plate, static = scene.frame(t), scene.plate(t), scene.static_mask(t)
        np.testing.assert_array_equal(img[static], plate[static])
        feature = scene.mask(t) > 0
        assert np.abs(img[feature].astype(int) - plate[feature].astype(int)).mean() > 20


def test_world_is_shared_across_camera_modes():
    # Frame 0 is the reference view for every camera, so it is the same picture.
    for kind in SCENE_KINDS:
        frames = [make_scene(kind, camera=c).frame(0).astype(int) for c in CAMERAS]
        assert max(np.abs(f - frames[0]).max() for f in frames) <= 1


def test_truth_to_json_round_trip():
    scene = make_scene("crossing", camera="panzoom", frames=30)
    data = scene.truth.to_json()
    text = json.dumps(data)
    back = Truth.from_json(json.loads(text))
    assert back.features == scene.truth.features
    for name in back.features:
        np.testing.assert_array_equal(back.lcat[name], scene.truth.lcat[name])
        np.testing.assert_array_equal(back.visible[name], scene.truth.visible[name])
    np.testing.assert_array_equal(back.camera, scene.truth.camera)
    assert back.depth == scene.truth.depth and back.bounces == scene.truth.bounces
    json.dumps(scene.params)
    assert scene.truth.camera.flags.writeable is False


@pytest.mark.parametrize(
    "kw, message",
    [
        ({"kind": "wobble"}, "unknown scene kind"),
        ({"kind": "bounce", "camera": "dolly"}, "unknown camera"),
        ({"kind": "bounce", "width": 16}, "width"),
        ({"kind": "bounce", "frames": 0}, "frames"),
        ({"kind": "bounce", "seed": -1}, "seed"),
        ({"kind": "bounce", "lighting": 1.0}, "lighting"),
        ({"kind": "bounce", "noise": -1.0}, "noise"),
        ({"kind": "bounce", "fps": 0.0}, "fps"),
        ({"kind": "pendulum", "restitution": 0.5}, "unknown option"),
        ({"kind": "bounce", "restitution": 1.2}, "restitution"),
    ],
)
def test_bad_arguments_are_clear_errors(kw, message):
    with pytest.raises(ValueError, match=message):
        make_scene(**kw)


def test_construction_is_cheap_and_frames_are_fast():
    t0 = time.perf_counter()
    scene = make_scene("crossing", camera="panzoom")
    assert time.perf_counter() - t0 < 0.05
    scene.frame(0)  # builds the world and textures once
    times = []
    for t in range(1, 90, 4):
        t0 = time.perf_counter()
        scene.frame(t)
        times.append(time.perf_counter() - t0)
    # About a millisecond on a laptop core without noise; generous for a loaded CI machine.
    assert np.median(times) < 0.02


@pytest.mark.parametrize("camera", CAMERAS)
def test_a_post_stands_in_front_of_the_feature_and_belongs_to_the_plate(camera):
    import cv2

    scene = make_scene("bounce", camera=camera, seed=3, post=True)
    x, half = scene.params["post"]
    assert make_scene(**scene.params).frame(40).tobytes() == scene.frame(40).tobytes()   # params rebuild it
    hidden = []
    for t in range(0, scene.frames, 3):
        post = scene.occluder_mask(t)
        assert post.any()
        img, plate = scene.frame(t), scene.plate(t)
        inner = cv2.erode(post.astype(np.uint8), np.ones((3, 5), np.uint8)) > 0   # off its anti-aliased edge
        np.testing.assert_array_equal(img[inner], plate[inner])     # nothing is ever drawn over it
        assert not (scene.mask(t) > 0)[post].any()                  # no feature pixel on it
        assert scene.static_mask(t)[inner].all()                    # it is the static world
        hidden.append(scene.truth.visible["ball"][t])
        # its width in image px is its width in reference px over the zoom (a roll tilts it a little)
        widths = post.sum(axis=1)
        zoom = np.sqrt(abs(np.linalg.det(scene.truth.camera[t][:2, :2])))
        assert abs(widths[widths > 0].mean() - 2 * half / zoom) <= 1.0
    assert min(hidden) < 0.9          # the ball passes behind it
    assert scene.truth.post == (x, half)
    assert Truth.from_json(json.loads(json.dumps(scene.truth.to_json()))).post == (x, half)


def test_without_a_post_nothing_changes():
    a, b = make_scene("crossing", seed=2), make_scene("crossing", seed=2, post=False)
    assert "post" not in a.params and a.frame(20).tobytes() == b.frame(20).tobytes()
    assert not a.occluder_mask(20).any() and a.truth.post is None
    with pytest.raises(ValueError, match="post"):
        make_scene("bounce", post=[1.0, -2.0])


def test_the_cli_and_the_op_offer_every_scene_kind():
    import typing

    from mcflow.cli import SCENES
    from mcflow.nodes import all_ops

    assert SCENES == SCENE_KINDS
    op = all_ops()["synthetic"]
    ann = op.params["scene"].annotation
    assert tuple(typing.get_args(typing.get_args(ann)[0] if typing.get_origin(ann) is typing.Annotated else ann)) \
        == SCENE_KINDS
