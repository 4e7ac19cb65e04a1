"""Two features may not claim the same pixels (issue 13, item 2): the one behind, or the less
confident, gives way (is occluded there, its pose interpolated), except a part and its parent."""

import numpy as np

from mcflow.synth import make_scene
from mcflow.vision.claims import shared_claims
from mcflow.vision.interpolate import occlude_more
from mcflow.vision.pipeline import track_clip
from mcflow.vision.tracks import FeatureTrack
from tests.vision.sources import Source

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


    tracks = track_clip(Source(sc), sc.truth.camera, dict(sc.outlines), 0)
    back = tracks.features["twin_b"]
    hidden = sc.truth.visible["twin_b"] < 0.5
    assert back.occluded[hidden].all()
    err = np.linalg.norm(back.centroid(sc.truth.camera) - sc.truth.center["twin_b"], axis=1)
    assert err.max() <= 1.0, err.max()


def test_a_tracker_kept_off_its_twins_pixels_does_not_swap_onto_it():
    """Seed 0 at 640x360: tracked on its own, the back twin follows the front one out of the
    crossing (hundreds of px off); kept off the front twin's pixels, it coasts behind it and
    picks its own ball up again; track_clip does that by itself."""
    from mcflow.vision.tracker import track_features

    sc = make_scene("twins", width=640, height=360, frames=120, seed=0, camera="pan", lighting=0.3, noise=2.0)


    frames, hom = Source(sc), sc.truth.camera
    front = track_features(frames, hom, {"twin_a": sc.outlines["twin_a"]}, 0)["twin_a"]
    record = {}
    alone = track_features(frames, hom, {"twin_b": sc.outlines["twin_b"]}, 0, record=record)["twin_b"]
    kept = track_features(frames, hom, {"twin_b": sc.outlines["twin_b"]}, 0, avoid={"twin_a": front})["twin_b"]
    seen = sc.truth.visible["twin_b"] >= 0.5
    truth = sc.truth.center["twin_b"]
    assert np.linalg.norm(alone.centroid(hom) - truth, axis=1)[seen].max() > 50.0   # the swap this prevents
    err = np.linalg.norm(kept.centroid(hom) - truth, axis=1)
    assert err[seen].max() <= 4.0, err[seen].max()
    # Resumed from the first run's record: the same frames until the crossing, and kept off too.
    resumed = track_features(frames, hom, {"twin_b": sc.outlines["twin_b"]}, 0, avoid={"twin_a": front},
                             resume=record)["twin_b"]
    np.testing.assert_array_equal(resumed.lcat[:40], alone.lcat[:40])
    err = np.linalg.norm(resumed.centroid(hom) - truth, axis=1)
    assert err[seen].max() <= 4.0, err[seen].max()
    whole = track_clip(frames, hom, dict(sc.outlines), 0)
    for name, ft in whole.features.items():
        err = np.linalg.norm(ft.centroid(hom) - sc.truth.center[name], axis=1)
        assert err[sc.truth.visible[name] >= 0.5].max() <= 5.0, name


def test_a_resumed_run_with_nothing_refused_is_the_recorded_run():
    """Resumed with an ``avoid`` that never meets the feature, every frame is the earlier run's."""
    from mcflow.vision.tracker import track_features

    sc = make_scene("crossing", width=320, height=180, frames=40, seed=3)
    far = track(name="far", xs=np.full(T, -500.0))
    far = FeatureTrack(name="far", frame=0, contour_ref=far.contour_ref, lcat=np.tile(far.lcat[:1], (40, 1)),
                       confidence=np.ones(40), error=np.zeros(40), occluded=np.zeros(40, bool))
    record = {}
    first = track_features(Source(sc), sc.truth.camera, {"ball": sc.outlines["ball"]}, 0, record=record)["ball"]
    again = track_features(Source(sc), sc.truth.camera, {"ball": sc.outlines["ball"]}, 0, avoid={"far": far},
                           resume=record)["ball"]
    np.testing.assert_array_equal(again.lcat, first.lcat)
    np.testing.assert_array_equal(again.occluded, first.occluded)
    assert sum(v[0] is not None for v in record["ball"].values()) <= 40 // 16 + 1   # states kept sparsely
