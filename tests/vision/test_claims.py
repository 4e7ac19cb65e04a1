"""Two features may not claim the same pixels (issue 13, item 2): the one behind, or the less
confident, gives way (is occluded there, its pose interpolated), except a part and its parent."""

import numpy as np

from mcflow.synth import make_scene
from mcflow.vision.claims import shared_claims
from mcflow.vision.interpolate import occlude_more
from mcflow.vision.pipeline import track_clip
from mcflow.vision.tracks import FeatureTrack

T = 20
DISC = np.stack([10 * np.cos(np.linspace(0, 2 * np.pi, 24, endpoint=False)),
                 10 * np.sin(np.linspace(0, 2 * np.pi, 24, endpoint=False))], axis=1).astype(np.float32)


def track(name, xs, conf=None):
    lcat = np.zeros((T, 4))
    lcat[:, 0], lcat[:, 2], lcat[:, 3] = 1.0, xs, 50.0
    return FeatureTrack(name=name, frame=0, contour_ref=DISC + (0.0, 0.0), lcat=lcat,
                        confidence=np.ones(T) if conf is None else np.asarray(conf, float),
                        error=np.zeros(T), occluded=np.zeros(T, bool))


def test_the_feature_behind_gives_way_where_both_claim_the_same_pixels():
    a = track("a", np.linspace(0, 95, T))            # a passes over b, which stands at x = 50
    b = track("b", np.full(T, 50.0))
    overlap = np.abs(np.linspace(0, 95, T) - 50.0) < 10 * 0.81   # discs overlapping > half their area
    claims = shared_claims({"a": a, "b": b}, {("a", "b")})
    np.testing.assert_array_equal(claims["b"], overlap)
    assert not claims["a"].any()
    claims = shared_claims({"a": a, "b": b}, {("b", "a")})
    np.testing.assert_array_equal(claims["a"], overlap)


def test_without_evidence_the_less_confident_gives_way_and_parts_may_overlap():
    conf = np.where(np.arange(T) < 10, 0.9, 0.6)
    a = track("a", np.linspace(0, 95, T), conf)
    b = track("b", np.full(T, 50.0), np.full(T, 0.8))
    claims = shared_claims({"a": a, "b": b}, set())
    hit = np.flatnonzero(claims["a"] | claims["b"])
    assert len(hit) and all(claims["a" if t >= 10 else "b"][t] for t in hit)
    assert not any(c.any() for c in shared_claims({"a": a, "b": b}, set(), {"a": "b"}).values())


def test_giving_way_interpolates_the_pose_across():
    xs = np.linspace(0, 95, T)
    xs[8:12] += 40.0                                  # slid onto something else for four frames
    a = track("a", xs)
    more = np.zeros(T, bool)
    more[8:12] = True
    fixed = occlude_more(a, more)
    assert fixed.occluded[8:12].all() and fixed.occluded.sum() == 4
    np.testing.assert_allclose(fixed.lcat[:, 2], np.linspace(0, 95, T), atol=1e-9)
    assert occlude_more(fixed, more) is fixed         # nothing new: the same track


def test_the_back_twin_is_occluded_through_the_crossing_not_on_its_twin():
    sc = make_scene("twins", width=480, height=270, frames=90, seed=1, camera="pan", lighting=0.3, noise=2.0)

    class Frames:
        def __len__(self):
            return len(sc)

        def get(self, t):
            return sc.frame(t)

    tracks = track_clip(Frames(), sc.truth.camera, dict(sc.outlines), 0)
    back = tracks.features["twin_b"]
    hidden = sc.truth.visible["twin_b"] < 0.5
    assert back.occluded[hidden].all()
    err = np.linalg.norm(back.centroid(sc.truth.camera) - sc.truth.center["twin_b"], axis=1)
    assert err.max() <= 1.0, err.max()
