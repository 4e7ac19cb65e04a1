"""Collisions (paper Sec. 4.2, Fig. 6) on exact paths: bounces found, a pendulum's turn not."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mcflow.synth.motion import BounceMotion, PendulumMotion, bounce_defaults, pendulum_defaults
from mcflow.vision.collisions import (CollisionSet, feature_collisions, impact_parameter, one_path, ordinate,
                                      path_noise, refine, unpredicted)
from mcflow.vision.tracks import FeatureTrack


def _track(path: np.ndarray, radius: float = 20.0, occluded=None) -> FeatureTrack:
    """A disc of ``radius`` whose centroid follows ``path`` (compensated pixels)."""
    a = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    disc = np.c_[radius * np.cos(a), radius * np.sin(a)].astype(np.float32)
    n = len(path)
    lcat = np.c_[np.ones(n), np.zeros(n), path]
    occ = np.zeros(n, bool) if occluded is None else np.asarray(occluded, bool)
    return FeatureTrack("ball", 0, disc, lcat, np.ones(n), np.zeros(n), occ)


def _bounce(seed: int, frames: int = 120, noise: float = 0.3):
    rng = np.random.default_rng(seed)
    opts = bounce_defaults(rng, 640, 360)
    motion = BounceMotion(opts, frames, 30.0)
    path = motion.pose(0, np.arange(frames, dtype=np.float64))[:, :2] + rng.normal(0, noise, (frames, 2))
    return path, motion, opts


def _tellable(motion: BounceMotion, frames: int) -> list[float]:
    """The bounces sampling can tell: flights of at least 4 frames either side, 3 frames left
    after, and not the settling contact (after which the ball rolls: no reflection)."""
    hits = np.array(motion.bounces(0, frames))
    out = []
    for i, b in enumerate(hits):
        before = b - (hits[i - 1] if i else 0.0)
        after = (hits[i + 1] if i + 1 < len(hits) else frames - 1) - b
        settles = abs(b / motion.fps - motion.rest_time) < 1e-9
        if before >= 4 and after >= 4 and b <= frames - 4 and not settles:
            out.append(float(b))
    return out


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("noise", [0.05, 0.3, 1.0])
def test_every_bounce_is_found_within_a_frame_with_its_plane(seed, noise):
    path, motion, opts = _bounce(seed, noise=noise)
    cols, assumed = feature_collisions(_track(path, opts["radius"]))
    found = np.array([c.t for c in cols])
    tellable = _tellable(motion, len(path))
    assert len(tellable) >= 5
    # bounces with a speed change well above the noise (the last tiny hops at 1 px noise are not)
    for b in tellable:
        k = int(np.argmin(np.abs(found - b)))
        c = cols[k]
        assert abs(c.t - b) <= 1.0, f"bounce {b:.2f}: nearest found {c.t:.2f}"
        if abs(c.v_out[1] - c.v_in[1]) > 20 * noise:
            angle = np.degrees(np.arccos(np.clip(-c.normal[1], -1, 1)))      # the floor's normal is -y
            assert angle <= 10.0, f"bounce {b:.2f}: normal {c.normal} is {angle:.1f} deg off"
            assert abs(c.impact - opts["radius"]) <= 1.0
            assert abs(c.y - (opts["floor_y"] - opts["radius"])) <= 1.0 + 3 * noise
    truth = np.array(motion.bounces(0, len(path)))
    assert all(np.min(np.abs(truth - t)) <= 1.0 for t in found), "a collision where nothing bounced"
    assert 0.5 * noise <= assumed <= 2.0 * noise + 0.05


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("noise", [0.05, 1.0])
def test_a_pendulum_turns_without_colliding(seed, noise):
    rng = np.random.default_rng(seed)
    motion = PendulumMotion(pendulum_defaults(rng, 640, 360), 240, 30.0)
    path = motion.pose(0, np.arange(240.0))[:, :2] + rng.normal(0, noise, (240, 2))
    assert feature_collisions(_track(path))[0] == ()


@pytest.mark.parametrize("rate", [0.03, 0.15])
def test_a_circle_and_a_straight_line_are_predicted(rate):
    t = np.arange(200.0)
    rng = np.random.default_rng(3)
    circle = np.c_[320 + 120 * np.cos(rate * t), 180 + 120 * np.sin(rate * t)] + rng.normal(0, 0.3, (200, 2))
    line = np.c_[10 + 4.0 * t, 50 + 0.5 * t] + rng.normal(0, 0.3, (200, 2))
    assert feature_collisions(_track(circle))[0] == ()
    assert feature_collisions(_track(line))[0] == ()


def test_a_one_frame_glitch_is_not_a_collision_and_occluded_frames_are_skipped():
    path, motion, opts = _bounce(2, noise=0.2)
    glitched = path.copy()
    glitched[30] += (6.0, -5.0)                          # the tracker off for one frame, mid-flight
    occluded = np.zeros(len(path), bool)
    occluded[60:64] = True
    glitched[60:64] = (9999.0, 9999.0)                   # nonsense where the track says it is occluded
    found = [c.t for c in feature_collisions(_track(glitched, opts["radius"], occluded))[0]]
    truth = np.array(motion.bounces(0, len(path)))
    assert all(np.min(np.abs(truth - t)) <= 1.0 for t in found)
    assert sum(np.min(np.abs(np.array(found) - b)) <= 1.0 for b in _tellable(motion, len(path))) >= 5


def test_the_instant_is_where_the_extrapolated_paths_meet():
    # a V-shaped path (constant velocity in, reflected out) with the contact at 20.3
    t = np.arange(40.0)
    tc = 20.3
    y = np.where(t < tc, 100 + 5.0 * (t - tc), 100 - 4.0 * (t - tc))
    path = np.c_[2.0 * t, y]
    valid = np.ones(len(t), bool)
    got = refine(path, valid, 21, 0, 40)
    assert got is not None
    when, point, v_in, v_out, spread = got
    assert abs(when - tc) < 0.02
    assert np.allclose(point, (2.0 * tc, 100.0), atol=0.05)
    assert np.allclose(v_in, (2.0, 5.0), atol=1e-6) and np.allclose(v_out, (2.0, -4.0), atol=1e-6)
    assert spread > 0
    # too near the end of the path to tell
    assert refine(path, valid, 38, 0, 40) is None
    # one straight path over the frames: nothing collided
    assert one_path(np.c_[2.0 * t, 3.0 * t], valid, 0, 40, 20, 0.1)
    assert not one_path(path, valid, 0, 40, 20, 0.1)
    assert unpredicted(np.c_[2.0 * t, 3.0 * t], valid, 0.1) == []
    assert path_noise(np.c_[2.0 * t, 3.0 * t], valid) == pytest.approx(0.05)       # the floor


@settings(max_examples=60, deadline=None)
@given(st.floats(-np.pi, np.pi), st.floats(0.2, 1.45), st.floats(1.0, 50.0), st.floats(0.3, 1.0))
def test_the_ordinate_of_a_reflection_is_the_plane_normal(phi, incidence, speed, restitution):
    normal = np.array([np.cos(phi), np.sin(phi)])
    along = np.array([-normal[1], normal[0]])
    v_in = speed * (np.sin(incidence) * along - np.cos(incidence) * normal)
    # equal angles, any loss of speed: the bisector is the normal
    v_out = restitution * speed * (np.sin(incidence) * along + np.cos(incidence) * normal)
    assert np.allclose(ordinate(v_in, v_out), normal, atol=1e-9)


def test_the_ordinate_when_the_feature_stops_or_starts():
    assert np.allclose(ordinate(np.array([3.0, 4.0]), np.zeros(2)), (-0.6, -0.8))
    assert np.allclose(ordinate(np.zeros(2), np.array([0.0, 2.0])), (0.0, 1.0))
    assert np.allclose(ordinate(np.array([1.0, 0.0]), np.array([-2.0, 0.0])), (-1.0, 0.0))


def test_the_impact_parameter_is_the_outline_reach_along_the_negative_ordinate():
    a = np.linspace(0, 2 * np.pi, 360, endpoint=False)
    disc = np.c_[10 + 7 * np.cos(a), 5 + 7 * np.sin(a)]
    assert impact_parameter(disc, (10, 5), np.array([0.0, -1.0])) == pytest.approx(7.0, abs=1e-3)
    box = np.array([[0, 0], [30, 0], [30, 10], [0, 10]], np.float64)       # 30 x 10, centre (15, 5)
    assert impact_parameter(box, (15, 5), np.array([0.0, -1.0])) == pytest.approx(5.0)
    assert impact_parameter(box, (15, 5), np.array([1.0, 0.0])) == pytest.approx(15.0)


def test_the_export_is_in_each_frame_own_pixels():
    from mcflow.vision.collisions import Collision

    hom = np.repeat(np.eye(3)[None], 10, axis=0)
    hom[6] = [[0.5, 0, 100], [0, 0.5, 50], [0, 0, 1]]        # frame 6 pixels -> reference: zoomed and shifted
    c = Collision(5.6, 150.0, 80.0, (0.0, -1.0), 10.0, (1.0, 5.0), (1.0, -4.0))
    js = CollisionSet(hom, {"ball": (c,)}, {"ball": 0.1}).to_json()
    (row,) = js["features"]["ball"]
    assert set(row) == {"t", "x", "y", "normal", "impact"}
    assert row["t"] == pytest.approx(5.6)
    assert (row["x"], row["y"]) == pytest.approx((100.0, 60.0))     # frame round(5.6) = 6
    assert row["normal"] == pytest.approx([0.0, -1.0]) and row["impact"] == pytest.approx(20.0)
