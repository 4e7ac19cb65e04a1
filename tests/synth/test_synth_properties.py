"""Property tests over seeds, sizes, kinds and cameras."""

from __future__ import annotations

import cv2
import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from mcflow.synth import CAMERAS, SCENE_KINDS, make_scene

_SETTINGS = settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@_SETTINGS
@given(
    kind=st.sampled_from(SCENE_KINDS),
    camera=st.sampled_from(CAMERAS),
    seed=st.integers(0, 2**32 - 1),
    width=st.integers(48, 360),
    height=st.integers(48, 240),
    frames=st.integers(1, 16),
)
def test_any_scene_is_consistent(kind, camera, seed, width, height, frames, mask_centroid):
    assume(0.75 <= width / height <= 2.5)
    scene = make_scene(kind, width=width, height=height, frames=frames, seed=seed, camera=camera)
    truth = scene.truth
    last = frames - 1
    for t in {0, last}:
        img = scene.frame(t)
        assert img.shape == (height, width, 3) and img.dtype == np.uint8
    assert truth.camera.shape == (frames, 3, 3)
    for k, name in enumerate(truth.features):
        assert truth.center[name].shape == (frames, 2) and truth.lcat[name].shape == (frames, 4)
        vis = truth.visible[name]
        assert np.all((vis >= 0) & (vis <= 1))
        c = truth.center[name]
        mapped = np.einsum("tij,tj->ti", truth.camera, np.c_[c, np.ones(frames)])[:, :2]
        np.testing.assert_allclose(mapped, truth.center_ref[name], atol=1e-9)
        for t in {0, last}:
            if vis[t] == 1.0:
                err = np.abs(mask_centroid(scene.mask(t), k + 1) - c[t])
                assert err.max() < 0.5
        assert all(0 <= b <= last for b in truth.bounces[name])
    # Frame 0: every feature starts fully in view, inside its outline.
    labels = scene.mask(0)
    for k, name in enumerate(truth.features):
        if truth.depth[name] == 0:
            assert truth.visible[name][0] == 1.0
        ys, xs = np.nonzero(labels == k + 1)
        contour = scene.outlines[name].reshape(-1, 1, 2)
        assert min(cv2.pointPolygonTest(contour, (float(x), float(y)), False) for x, y in zip(xs, ys)) > 0


@_SETTINGS
@given(seed=st.integers(0, 2**32 - 1), t=st.integers(0, 29), kind=st.sampled_from(SCENE_KINDS))
def test_rendering_is_a_pure_function_of_params(seed, t, kind):
    a = make_scene(kind, seed=seed, frames=30, width=96, height=64, noise=2.0, lighting=0.2)
    b = make_scene(**a.params)
    assert a.frame(t).tobytes() == b.frame(t).tobytes()
    assert a.mask(t).tobytes() == b.mask(t).tobytes()
