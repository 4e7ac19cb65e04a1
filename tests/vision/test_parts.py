"""Articulated subjects outlined as parts (issue 13, item 5): ``parent`` links in the outline file,
parents tracked first and carrying their parts, occluded parts interpolated in their parent's frame."""

import json

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mcflow.synth import make_scene
from mcflow.vision.lcat import lcat_matrix, to_centered
from mcflow.vision.outlines import OutlineError, load_outlines
from mcflow.vision.parts import absolute, carried, parent_matrices, relative, tracking_order
from mcflow.vision.pipeline import track_clip
from mcflow.vision.track_overlay import draw_tracks
from tests.vision.sources import Source
from mcflow.vision.interpolate import interpolate_occluded

TRI = [[10, 10], [40, 10], [25, 40]]
SQ = [[50, 50], [80, 50], [80, 80], [50, 80]]


def test_a_part_names_its_parent_in_the_file(tmp_path):
    p = tmp_path / "o.json"
    p.write_text(json.dumps({"frame": 0, "features": {"racket": {"outline": TRI, "parent": "body"}, "body": SQ,
                                                      "ball": {"outline": SQ}}}))
    out = load_outlines(p, image_size=(100, 100))
    assert list(out.features) == ["racket", "body", "ball"]
    assert out.parents == {"racket": "body"}
    np.testing.assert_array_equal(out.features["racket"], np.float32(TRI))
    assert tracking_order(out.features, out.parents) == ["body", "racket", "ball"]


def test_a_mask_gets_its_parents_from_the_param(tmp_path):
    labels = np.zeros((100, 100), np.uint8)
    labels[10:40, 10:40], labels[50:90, 50:90] = 1, 2
    p = tmp_path / "m.png"
    cv2.imwrite(str(p), labels)
    out = load_outlines(p, names=["arm", "body"], parents={"arm": "body"})
    assert out.parents == {"arm": "body"}
    with pytest.raises(OutlineError, match="'leg' is not an outlined feature"):
        load_outlines(p, names=["arm", "body"], parents={"leg": "body"})


@pytest.mark.parametrize("feats, parents, words", [
    ({"a": {"outline": TRI, "parent": "b"}, "b": {"outline": SQ, "parent": "a"}}, None, "loop (a -> b -> a)"),
    ({"a": {"outline": TRI, "parent": "b"}, "b": SQ}, {"a": "c"}, "parent 'b' but parents gives 'c'"),
    ({"a": {"outline": TRI, "parent": "b"}, "b": SQ, "c": SQ}, {"c": "c"}, "names itself"),
    ({"a": {"outline": TRI, "parent": "b", "joint": [1, 2]}, "b": SQ}, None, "unknown key(s) ['joint']"),
])
def test_bad_links_are_one_clear_error(feats, parents, words):
    with pytest.raises(OutlineError) as e:
        load_outlines({"frame": 0, "features": feats}, parents=parents)
    assert words in str(e.value)


similarity = st.tuples(st.floats(0.7, 1.4), st.floats(-3.0, 3.0), st.floats(-200, 200), st.floats(-200, 200))


@settings(max_examples=60, deadline=None)
@given(similarity, similarity, similarity)
def test_a_carried_part_keeps_its_pose_relative_to_the_parent(p_prev, p_now, part):
    center = np.array([30.0, -12.0])
    m_prev, m_now = lcat_matrix(*p_prev), lcat_matrix(*p_now)
    q_prev = to_centered(part, center)
    q = carried(q_prev, center, m_prev, m_now)
    rel = relative(np.stack([q_prev, q]), center, np.stack([m_prev, m_now]))
    np.testing.assert_allclose(rel[1], rel[0], atol=1e-6)
    back = absolute(rel, center, np.stack([m_prev, m_now]), np.stack([q_prev, q]))
    np.testing.assert_allclose(back, np.stack([q_prev, q]), atol=1e-6)
    assert carried(q_prev, center, np.full((3, 3), np.nan), m_now) is None   # the parent was lost


def test_a_hidden_part_turns_with_its_parent():
    """The hand held rigidly at the body's edge (no swing), hidden for 30 frames as the body turns
    and arcs: interpolated straight across, it cuts the corner; in the body's frame it is exact."""
    sc = make_scene("parts", frames=90, seed=1, camera="pan", swing=0.0)
    tr = sc.truth
    center = tr.center_ref["hand"][0]
    q = to_centered(tr.lcat["hand"], center)
    hidden = np.zeros(90, bool)
    hidden[30:60] = True
    straight = interpolate_occluded(q, hidden)
    mats = parent_matrices(tr.lcat["body"])
    turned = absolute(interpolate_occluded(relative(q, center, mats), hidden), center, mats, q)
    err_straight = np.linalg.norm(straight[:, 2:] - q[:, 2:], axis=1).max()
    err_turned = np.linalg.norm(turned[:, 2:] - q[:, 2:], axis=1).max()
    assert err_straight > 3.0
    assert err_turned < 1e-6


@pytest.fixture(scope="module")
def parts_tracked():
    sc = make_scene("parts", width=480, height=270, frames=60, seed=2, camera="pan", noise=2.0)


    return sc, track_clip(Source(sc), sc.truth.camera, dict(sc.outlines), 0, parents=sc.parents)


def test_both_parts_are_tracked_and_linked(parts_tracked):
    sc, tracks = parts_tracked
    assert tracks.parents == {"hand": "body"}
    assert list(tracks.features) == ["body", "hand"]
    for name, ft in tracks.features.items():
        err = np.linalg.norm(ft.centroid(sc.truth.camera) - sc.truth.center[name], axis=1)
        # The body's centroid is that of its visible part: the hand hides a corner of it.
        assert np.median(err) <= (2.0 if name == "body" else 1.0), (name, np.median(err))
        assert err.max() <= 3.0, (name, err.max())
        assert not ft.occluded.any() and not ft.lost.any()
    exported = tracks.to_json()["features"]
    assert exported["hand"]["parent"] == "body" and exported["body"]["parent"] is None


def test_the_overlay_joins_a_part_to_its_parent(parts_tracked):
    sc, tracks = parts_tracked
    t = 30
    h = tracks.homographies[t]
    a, b = (tracks.features[n].centroid_at(t, h) for n in ("hand", "body"))
    frame = np.zeros((sc.height, sc.width, 3), np.uint8)
    drawn = draw_tracks(frame, tracks, t, {})
    unlinked = draw_tracks(frame, type(tracks)(**{**tracks.__dict__, "parents": {}}), t, {})
    x, y = np.round(0.5 * (a + b)).astype(int)
    patch = (slice(y - 3, y + 4), slice(x - 3, x + 4))
    assert drawn[patch].max() == 255 and (drawn[patch] == 255).all(axis=2).any()
    assert not (unlinked[patch] == 255).all(axis=2).any()
