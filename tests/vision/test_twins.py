"""Identities among look-alikes (issue 13, item 2, as far as it is measured): two identical balls
cross, one in front of the other, among four objects; through H.264 with lighting and noise, each
tracker stays on its own object and the depth order of the pairs that overlap comes out right."""

import numpy as np
import pytest

import mcflow.io as mio
from mcflow.depth.graph import order_features
from mcflow.synth import make_scene
from mcflow.vision.pipeline import track_clip
from tests.vision.sources import Source

W, H, T = 480, 270, 60


@pytest.fixture(scope="module", params=[0, 5])
def twins(request, tmp_path_factory):
    sc = make_scene("twins", width=W, height=H, frames=T, seed=request.param, camera="pan", lighting=0.3,
                    noise=2.0)
    path = tmp_path_factory.mktemp("clips") / f"twins_{request.param}.mp4"
    with mio.VideoWriter(path, W, H, 30) as w:
        for t in range(T):
            w.write(sc.frame(t))
    reader = mio.open_frames(path)
    tracks = track_clip(Source(reader), sc.truth.camera, dict(sc.outlines), 0)
    reader.close()
    return sc, tracks


def test_every_tracker_stays_on_its_own_object(twins):
    sc, tracks = twins
    for name, ft in tracks.features.items():
        err = np.linalg.norm(ft.centroid(sc.truth.camera) - sc.truth.center[name], axis=1)
        seen = sc.truth.visible[name] >= 0.5
        assert err[seen].max() <= 4.0, (name, float(err[seen].max()))   # a swap would be a twin's width off
        assert np.median(err[seen]) <= 1.0, name
        assert not ft.lost.any(), name


def test_the_front_twin_is_ordered_in_front(twins):
    sc, tracks = twins
    codes = order_features(tracks.evidence, list(tracks.features))[0].codes
    assert codes["twin_a"] < codes["twin_b"], codes
    assert sc.truth.depth["twin_a"] < sc.truth.depth["twin_b"]
