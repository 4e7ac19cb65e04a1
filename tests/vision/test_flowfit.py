"""The dense-flow measurement (issue 13, item 1; mcflow/vision/flowfit.py): the pose the flow moves a
feature to, the support that says how much of it is seen moving, and how the tracker keeps the
poses it measures."""

import cv2
import numpy as np
from hypothesis import given, settings, strategies as st

from mcflow.vision.flowfit import flow_pose
from mcflow.vision.interpolate import kept_measured
from mcflow.vision.lcat_fit import appearance_image
from mcflow.vision.tracked import init_feature

W, H, R = 240, 180, 24.0
C = np.array([100.0, 90.0])


def _texture(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    tex = np.zeros((128, 128, 3), np.float32)
    tex[:] = (220, 40, 30)
    for _ in range(60):
        colour = [(220, 40, 30), (240, 210, 40), (250, 250, 250)][int(rng.integers(0, 3))]
        cv2.circle(tex, (int(rng.integers(0, 128)), int(rng.integers(0, 128))), int(rng.integers(6, 14)), colour, -1)
    return tex


def _frame(centre, scale, seed=0, cover_below=None) -> np.ndarray:
    """A textured disc of radius ``R * scale`` at ``centre`` on a bluish grey background; rows from
    ``cover_below`` down hidden by a green occluder."""
    rng = np.random.default_rng(99)
    bg = cv2.GaussianBlur(rng.normal(110, 30, (H, W, 3)).astype(np.float32), (0, 0), 3) + (0, 0, 30)
    k = scale * R / 48
    m = np.array([[k, 0, centre[0] - 64 * k], [0, k, centre[1] - 64 * k]])
    layer = cv2.warpAffine(_texture(seed), m, (W, H), flags=cv2.INTER_LINEAR)
    mask = np.zeros((H, W), np.float32)
    cv2.circle(mask, tuple(int(round(v * 16)) for v in centre), int(round(scale * R * 16)), 1.0, -1, cv2.LINE_AA, 4)
    img = bg * (1 - mask[..., None]) + layer * mask[..., None]
    if cover_below is not None:
        img[cover_below:] = (40, 150, 50)
    return np.clip(img, 0, 255).astype(np.uint8)


def _feature(rgb):
    ang = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    outline = C + R * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    return init_feature("disc", outline, rgb, gray, appearance_image(rgb, 1.0), np.eye(3), "harris", None)[0]


def _gray(rgb):
    return cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)


def test_the_flow_pose_is_the_similarity_that_moved_the_feature():
    f0 = _frame(C, 1.0)
    f1 = _frame(C + (4.0, -3.0), 1.06)
    feat = _feature(f0)
    q, support = flow_pose(feat, _gray(f0), _gray(f1), f1, np.eye(3), np.eye(3), feat.q_prev)
    assert abs(np.exp(q[0]) - 1.06) < 0.02
    assert abs(q[1]) < 0.03
    np.testing.assert_allclose(q[2:], feat.center + (4.0, -3.0), atol=0.6)
    assert support > 0.8            # seen whole, moving together


def test_support_falls_with_the_part_hidden_and_the_pose_still_follows_what_is_seen():
    f0 = _frame(C, 1.0)
    feat = _feature(f0)
    f1 = _frame(C + (3.0, 0.0), 1.0, cover_below=int(C[1] + 4))   # a little more than half hidden
    q, support = flow_pose(feat, _gray(f0), _gray(f1), f1, np.eye(3), np.eye(3), feat.q_prev)
    assert 0.3 < support < 0.7
    np.testing.assert_allclose(q[2:], feat.center + (3.0, 0.0), atol=1.0)


def test_nothing_of_the_feature_under_its_outline_gives_no_pose():
    f0 = _frame(C, 1.0)
    feat = _feature(f0)
    f1 = _frame(C, 1.0, cover_below=0)   # all green
    assert flow_pose(feat, _gray(f0), _gray(f1), f1, np.eye(3), np.eye(3), feat.q_prev) is None


def test_the_flow_pose_depends_on_its_inputs_alone():
    """A reused DIS instance carried state from one call into the next (other flow for the same
    frames after another clip's): each call must give the same answer whatever ran before."""
    f0, f1 = _frame(C, 1.0), _frame(C + (2.0, 1.0), 1.03)
    feat = _feature(f0)
    first = flow_pose(feat, _gray(f0), _gray(f1), f1, np.eye(3), np.eye(3), feat.q_prev)
    other0, other1 = _frame(C + 20, 0.6, seed=5), _frame(C + 23, 0.62, seed=5)
    smaller = feat.q_prev + (np.log(0.6), 0.0, 20.0, 20.0)   # another crop size in between
    flow_pose(feat, _gray(other0), _gray(other1), other1, np.eye(3), np.eye(3), smaller)
    again = flow_pose(feat, _gray(f0), _gray(f1), f1, np.eye(3), np.eye(3), feat.q_prev)
    np.testing.assert_array_equal(first[0], again[0])
    assert first[1] == again[1]


def test_short_occlusions_are_interpolated_long_ones_keep_their_measured_poses():
    occ = np.array([0, 1, 1, 1, 0, 0, 1, 1, 1, 1, 1, 1, 0], bool)
    meas = np.array([0, 1, 1, 0, 0, 0, 1, 0, 1, 1, 1, 0, 0], bool)
    keep = kept_measured(occ, meas, 4)
    np.testing.assert_array_equal(keep, [0, 0, 0, 0, 0, 0, 1, 0, 1, 1, 1, 0, 0])


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.booleans(), st.booleans()), min_size=1, max_size=40), st.integers(0, 10))
def test_kept_poses_are_measured_occluded_frames_of_runs_longer_than_the_limit(flags, shortest):
    occ = np.array([o for o, _ in flags], bool)
    meas = np.array([m for _, m in flags], bool)
    keep = kept_measured(occ, meas, shortest)
    assert not (keep & ~(occ & meas)).any()
    for t in np.flatnonzero(occ & meas):
        a = t
        while a > 0 and occ[a - 1]:
            a -= 1
        b = t
        while b + 1 < len(occ) and occ[b + 1]:
            b += 1
        assert keep[t] == (b - a + 1 > shortest)


def test_with_flow_on_the_back_twin_is_not_carried_off_by_its_look_alike():
    """Twins seed 0 at 640x360, the back twin tracked on its own: without the flow it follows the
    front twin out of the crossing (hundreds of px off); measured by the flow of what is seen of it
    (its own half moving its own way), it stays on its ball."""
    from mcflow.synth import make_scene
    from mcflow.vision.tracker import track_features
    from tests.vision.sources import Source

    sc = make_scene("twins", width=640, height=360, frames=120, seed=0, camera="pan", lighting=0.3, noise=2.0)
    frames, hom = Source(sc), sc.truth.camera
    seen = sc.truth.visible["twin_b"] >= 0.5
    truth = sc.truth.center["twin_b"]
    errs = {}
    for flow in (False, True):
        tr = track_features(frames, hom, {"twin_b": sc.outlines["twin_b"]}, 0, flow=flow)["twin_b"]
        errs[flow] = np.linalg.norm(tr.centroid(hom) - truth, axis=1)[seen].max()
    assert errs[False] > 50.0
    assert errs[True] <= 5.0, errs[True]
