"""Boundary sampling, trailing edges and correspondence trails (paper Sec. 4.1) on synthetic motion."""

from __future__ import annotations


import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mcflow.cues.model import TrailSet
from mcflow.cues.trails import (
    boundary_samples,
    clip_trails,
    correspondence_trails,
    feature_edge,
)
from mcflow.vision.tracks import FeatureTrack, TrackSet


def ellipse(c, a, b, n=256, ccw=True) -> np.ndarray:
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    if not ccw:
        t = t[::-1]
    return np.stack([c[0] + a * np.cos(t), c[1] + b * np.sin(t)], 1).astype(np.float32)


def circle(c, r, n=256, ccw=True) -> np.ndarray:
    return ellipse(c, r, r, n, ccw)


def square(c, h, ccw=True) -> np.ndarray:
    p = np.array([[-h, -h], [h, -h], [h, h], [-h, h]], np.float64) + c
    return (p if ccw else p[::-1]).astype(np.float32)


def lcat_about(c_ref, s, theta, mu) -> np.ndarray:
    """(T, 4) LCAT params that scale by s and rotate by theta about ``c_ref`` and move it to ``mu``."""
    s, theta, mu = np.asarray(s, float), np.asarray(theta, float), np.asarray(mu, float)
    c, sn = np.cos(theta) * s, np.sin(theta) * s
    u = mu[:, 0] - (c * c_ref[0] - sn * c_ref[1])
    v = mu[:, 1] - (sn * c_ref[0] + c * c_ref[1])
    return np.stack([s, theta, u, v], 1)


def track(ref, lcat, name="f", occluded=None) -> FeatureTrack:
    n = len(lcat)
    occ = np.zeros(n, bool) if occluded is None else np.asarray(occluded, bool)
    return FeatureTrack(name, 0, ref, np.asarray(lcat, np.float64), np.ones(n), np.zeros(n), occ)


def translating(ref, c, vel, frames) -> FeatureTrack:
    t = np.arange(frames)[:, None]
    mu = np.asarray(c, float) + t * np.asarray(vel, float)
    return track(ref, lcat_about(c, np.ones(frames), np.zeros(frames), mu))


# --- boundary sampling -------------------------------------------------------------------------


@pytest.mark.parametrize("radius", [12.0, 30.0, 80.0])
def test_circle_samples_spacing_radius_and_curvature(radius):
    c = np.array([100.0, 90.0])
    pts, normals, curv = boundary_samples(circle(c, radius), 4.0)
    n_expected = round(2 * np.pi * radius / 4.0)
    assert abs(len(pts) - n_expected) <= 1
    step = np.linalg.norm(np.diff(np.concatenate([pts, pts[:1]]), axis=0), axis=1)
    np.testing.assert_allclose(step, 4.0, rtol=0.05)
    np.testing.assert_allclose(np.linalg.norm(pts - c, axis=1), radius, atol=0.05)
    np.testing.assert_allclose(curv, 1.0 / radius, rtol=0.10)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-12)
    assert pts.dtype == normals.dtype == curv.dtype == np.float64


@pytest.mark.parametrize("ccw", [True, False])
def test_normals_point_outward_for_both_orientations(ccw):
    c = np.array([50.0, 40.0])
    pts, normals, _ = boundary_samples(circle(c, 20.0, ccw=ccw), 3.0)
    radial = (pts - c) / np.linalg.norm(pts - c, axis=1, keepdims=True)
    assert (radial * normals).sum(1).min() > 0.999

    pts, normals, curv = boundary_samples(square(c, 15.0, ccw=ccw), 2.0)
    r = pts - c
    side = np.abs(np.abs(r[:, 0]) - np.abs(r[:, 1])) > 5.0  # well away from the corners
    axis = np.where(np.abs(r[:, [0]]) > np.abs(r[:, [1]]), [[1.0, 0.0]], [[0.0, 1.0]])
    expect = axis * np.sign(r)
    np.testing.assert_allclose(normals[side], expect[side], atol=1e-9)
    assert ((r * normals).sum(1) > 0).all()
    # straight sides are flat; the curvature sits at the corners
    np.testing.assert_allclose(curv[side], 0.0, atol=1e-9)
    corner = np.abs(np.abs(r[:, 0]) - np.abs(r[:, 1])) < 1.0
    assert curv[corner].min() > 0.1


def test_degenerate_contours_give_no_samples():
    for contour in (np.zeros((0, 2)), np.array([[5.0, 5.0]]), np.array([[3.0, 3.0]] * 4)):
        pts, normals, curv = boundary_samples(contour, 4.0)
        assert pts.shape == (0, 2) and normals.shape == (0, 2) and curv.shape == (0,)


def test_hull_distance_of_a_notched_square():
    # a 40 px square with a 10 px deep notch cut into its top side (y down)
    notch = np.array([[0, 0], [15, 0], [15, 10], [25, 10], [25, 0], [40, 0], [40, 40], [0, 40]], np.float32)
    e = feature_edge(track(notch + 20, np.tile([1.0, 0.0, 0.0, 0.0], (3, 1))), 1, spacing=1.0)
    p = e.points - 20
    bottom = (np.abs(p[:, 1] - 10) < 1e-6) & (p[:, 0] > 15.5) & (p[:, 0] < 24.5)
    wall = ((np.abs(p[:, 0] - 15) < 1e-6) | (np.abs(p[:, 0] - 25) < 1e-6)) & (p[:, 1] > 0.5) & (p[:, 1] < 9.5)
    assert bottom.sum() >= 7 and wall.sum() >= 14
    np.testing.assert_allclose(e.hull_dist[bottom], 10.0, atol=1e-9)
    np.testing.assert_allclose(e.hull_dist[wall], p[wall, 1], atol=1e-9)
    outer = ~bottom & ~wall & ~((p[:, 0] > 14.5) & (p[:, 0] < 25.5) & (p[:, 1] > 0.5))
    np.testing.assert_allclose(e.hull_dist[outer], 0.0, atol=1e-9)
    assert not e.trailing.any() and not e.motion.any()  # at rest


# --- trailing edges ----------------------------------------------------------------------------


@pytest.mark.parametrize("ccw", [True, False])
def test_translating_circle_trails_with_its_left_half(ccw):
    c = np.array([100.0, 80.0])
    ft = translating(circle(c, 30.0, ccw=ccw), c, (3.0, 0.0), 5)
    for t in (0, 2, 4):  # one-sided ends and the central difference
        e = feature_edge(ft, t, spacing=4.0)
        np.testing.assert_allclose(e.motion, np.tile([3.0, 0.0], (len(e.points), 1)), atol=1e-9)
        cx = c[0] + 3.0 * t
        clear = np.abs(e.points[:, 0] - cx) > 4.0  # more than one sample from +-90 degrees
        assert np.array_equal(e.trailing[clear], e.points[clear, 0] < cx)
        assert abs(int(e.trailing.sum()) - len(e.points) / 2) <= 1
        np.testing.assert_allclose(e.hull_dist, 0.0, atol=1e-6)


@pytest.mark.parametrize("ccw", [True, False])
def test_rotating_square_trailing_matches_the_analytic_sign(ccw):
    c, h, omega, frames = np.array([60.0, 60.0]), 20.0, 0.05, 7
    theta = omega * np.arange(frames)
    ft = track(square(c, h, ccw=ccw), lcat_about(c, np.ones(frames), theta, np.tile(c, (frames, 1))))
    t = 3
    e = feature_edge(ft, t, spacing=2.0, min_speed=0.0)
    r = e.points - c
    # central difference of rotations by +-omega: sin(omega) * (omega-hat x r)
    np.testing.assert_allclose(e.motion, np.sin(omega) * np.stack([-r[:, 1], r[:, 0]], 1), atol=1e-9)
    # analytic outward normal of the side each sample is on, from the unrotated square
    ct, sn = np.cos(theta[t]), np.sin(theta[t])
    r0 = r @ np.array([[ct, -sn], [sn, ct]])
    axis = np.where(np.abs(r0[:, [0]]) > np.abs(r0[:, [1]]), [[1.0, 0.0]], [[0.0, 1.0]])
    n = (axis * np.sign(r0)) @ np.array([[ct, -sn], [sn, ct]]).T
    analytic = omega * (-r[:, 1] * n[:, 0] + r[:, 0] * n[:, 1])
    valid = (np.abs(analytic) > 0.05) & (np.abs(np.abs(r0[:, 0]) - np.abs(r0[:, 1])) > 1.0)
    assert valid.sum() > 0.7 * len(e.points)
    assert np.array_equal(e.trailing[valid], analytic[valid] < 0)
    assert 0.4 < e.trailing.mean() < 0.6


def test_one_frame_clip_has_zero_motion_and_no_trails():
    c = np.array([40.0, 40.0])
    ft = track(circle(c, 10.0), [[1.0, 0.0, 0.0, 0.0]])
    e = feature_edge(ft, 0)
    assert len(e.points) > 10 and not e.motion.any() and not e.trailing.any()
    assert correspondence_trails(ft) == []


@settings(max_examples=40, deadline=None)
@given(angle=st.floats(0.0, 2 * np.pi), speed=st.floats(0.6, 6.0), radius=st.floats(8.0, 60.0),
       ccw=st.booleans(), t=st.integers(0, 3))
def test_trailing_half_faces_away_from_any_motion(angle, speed, radius, ccw, t):
    c = np.array([200.0, 150.0])
    vel = speed * np.array([np.cos(angle), np.sin(angle)])
    ft = translating(circle(c, radius, ccw=ccw), c, vel, 4)
    e = feature_edge(ft, t, spacing=3.0)
    along = (e.points - (c + t * vel)) @ (vel / speed)
    clear = np.abs(along) > 3.0
    assert np.array_equal(e.trailing[clear], along[clear] < 0)
    np.testing.assert_allclose(e.motion, np.tile(vel, (len(e.points), 1)), atol=1e-9)


# --- correspondence trails ---------------------------------------------------------------------


def test_translating_circle_trails_are_straight_and_follow_the_velocity():
    c, vel, frames, radius = np.array([80.0, 120.0]), np.array([2.5, -1.0]), 12, 25.0
    trails = correspondence_trails(translating(circle(c, radius), c, vel, frames), spacing=4.0)
    n_trailing = int(feature_edge(translating(circle(c, radius), c, vel, frames), 5).trailing.sum())
    assert len(trails) >= n_trailing - 2
    full = [tr for tr in trails if tr.t0 == 0 and tr.t1 == frames - 1]
    assert len(full) >= 0.8 * len(trails)
    for tr in trails:
        assert tr.feature == "f"
        np.testing.assert_allclose(np.diff(tr.points, axis=0), np.tile(vel, (len(tr.points) - 1, 1)), atol=0.5)
        # behind the centroid, on the boundary
        mu = c + np.arange(tr.t0, tr.t1 + 1)[:, None] * vel
        assert ((tr.points - mu) @ vel < 0).all()
        np.testing.assert_allclose(np.linalg.norm(tr.points - mu, axis=1), radius, atol=0.05)
        np.testing.assert_allclose(tr.curvature, 1.0 / radius, rtol=0.10)
        np.testing.assert_allclose(tr.hull_dist, 0.0, atol=1e-6)


def test_spinning_circle_gives_silhouette_trails_not_point_trajectories():
    # the circle spins at 0.2 rad/frame (6 px/frame at its rim) while it translates: the per-point
    # LCAT would give cycloids, the silhouette just translates
    c, vel, frames, radius = np.array([100.0, 100.0]), np.array([3.0, 0.0]), 10, 30.0
    mu = c + np.arange(frames)[:, None] * vel
    ft = track(circle(c, radius), lcat_about(c, np.ones(frames), 0.2 * np.arange(frames), mu))
    trails = correspondence_trails(ft, spacing=4.0, min_speed=0.5)
    assert len(trails) >= 10 and max(len(tr.points) for tr in trails) == frames
    for tr in trails:
        r = tr.points - mu[tr.t0: tr.t1 + 1]
        turn = np.diff(np.unwrap(np.arctan2(r[:, 1], r[:, 0])))
        assert np.abs(turn).max() < 0.02  # the spin is 0.2 rad/frame
        np.testing.assert_allclose(np.diff(tr.points, axis=0), np.tile(vel, (len(tr.points) - 1, 1)), atol=0.5)


def test_links_follow_the_centroid_transform_of_a_heading_locked_shape():
    # an ellipse that keeps its long axis along its circular path: the centroid's direction turns
    # by 0.08 rad/frame, and so does the shape, so each link is that rotation about the centroid
    frames, omega = 20, 0.08
    t = np.arange(frames)
    c0 = np.array([50.0, 50.0])
    alpha = omega * t
    mu = np.stack([150 + 60 * np.cos(alpha), 150 + 60 * np.sin(alpha)], 1)
    ft = track(ellipse(c0, 20.0, 12.0, 96), lcat_about(c0, np.ones(frames), alpha + np.pi / 2, mu))
    trails = correspondence_trails(ft, spacing=3.0)
    assert sum(len(tr.points) >= frames - 2 for tr in trails) >= 10
    rot = np.array([[np.cos(omega), -np.sin(omega)], [np.sin(omega), np.cos(omega)]])
    for tr in trails:
        ts = np.arange(tr.t0, tr.t1)
        q = mu[ts + 1] + (tr.points[:-1] - mu[ts]) @ rot.T
        # the first and last frames see the centroid's direction by one-sided differences
        inner = (ts >= 1) & (ts + 1 <= frames - 2)
        np.testing.assert_allclose(tr.points[1:][inner], q[inner], atol=1e-6)
        assert (np.linalg.norm(tr.points[1:] - q, axis=1) <= 3.0).all()


def test_growing_square_links_scale_about_the_centroid():
    # a square growing 8 %/frame: the scale of the link transform keeps a point at the same place
    # along its side (without it, points off the axis would land up to 1.6 px away)
    c, frames, k = np.array([100.0, 100.0]), 8, 1.08
    s = k ** np.arange(frames)
    mu = c + np.arange(frames)[:, None] * np.array([3.0, 0.0])
    ft = track(square(c, 20.0), lcat_about(c, s, np.zeros(frames), mu))
    trails = correspondence_trails(ft, spacing=1.0)
    assert sum(len(tr.points) == frames for tr in trails) >= 20
    for tr in trails:
        ts = np.arange(tr.t0, tr.t1)
        q = mu[ts + 1] + k * (tr.points[:-1] - mu[ts])
        assert (np.linalg.norm(tr.points[1:] - q, axis=1) <= 0.5 * k + 1e-6).all()


def test_shrinking_feature_merges_trails_closest_first():
    # the boundary loses samples every frame, so several trails reach one sample: the one whose
    # transformed point is closest goes on, the others end there
    c, frames, spacing = np.array([100.0, 100.0]), 20, 4.0
    mu = c + np.arange(frames)[:, None] * np.array([2.0, 0.0])
    s = 1.0 - 0.03 * np.arange(frames)
    ft = track(circle(c, 40.0), lcat_about(c, s, np.zeros(frames), mu))
    trails = correspondence_trails(ft, spacing=spacing, min_length=2)
    at = {}  # (frame, sample point) -> trail index
    for n, tr in enumerate(trails):
        for i, p in enumerate(tr.points):
            key = (tr.t0 + i, round(float(p[0]), 9), round(float(p[1]), 9))
            assert key not in at  # no two trails share a point
            at[key] = n
    ended = 0
    for t in range(frames - 1):
        here = [(n, tr.points[t - tr.t0]) for n, tr in enumerate(trails) if tr.t0 <= t <= tr.t1]
        nxt = feature_edge(ft, t + 1, spacing=spacing, min_speed=0.5)
        cand = nxt.points[nxt.trailing]
        claims = {}
        for n, p in here:
            q = mu[t + 1] + (s[t + 1] / s[t]) * (p - mu[t])
            d = np.linalg.norm(cand - q, axis=1)
            claims.setdefault(int(np.argmin(d)), []).append((float(d.min()), n))
        for j, who in claims.items():
            winner = min(who)[1]
            key = (t + 1, round(float(cand[j, 0]), 9), round(float(cand[j, 1]), 9))
            assert at[key] == winner
            for _, n in who:
                if n != winner:
                    assert trails[n].t1 == t  # the others end here
                    ended += 1
    assert ended >= 5
    full = [tr for tr in trails if tr.t0 == 0 and tr.t1 == frames - 1]
    assert len(full) >= 5
    for tr in full:  # the survivors shrink towards the centroid with the feature
        np.testing.assert_allclose(np.linalg.norm(tr.points - mu, axis=1), 40.0 * s, atol=0.05)


def arc_track(frames=60, ccw=True) -> tuple[FeatureTrack, np.ndarray]:
    """An ellipse whose centroid runs along a circular arc while it turns (slightly faster than its
    heading) and grows from scale 1 to 1.5."""
    t = np.arange(frames)
    c0 = np.array([50.0, 50.0])
    alpha = 0.3 + 0.02 * t
    mu = np.stack([200 + 120 * np.cos(alpha), 200 + 120 * np.sin(alpha)], 1)
    s = 1.0 + 0.5 * t / (frames - 1)
    lcat = lcat_about(c0, s, alpha + 0.005 * t, mu)
    return track(ellipse(c0, 24.0, 16.0, 128, ccw), lcat, name="arc"), mu


@pytest.mark.parametrize("ccw", [True, False])
def test_trails_on_an_arc_while_rotating_and_scaling(ccw):
    ft, mu = arc_track(ccw=ccw)
    spacing = 4.0
    trails = correspondence_trails(ft, spacing=spacing)
    assert len(trails) >= 10
    assert sum(len(tr.points) >= 30 for tr in trails) >= 8
    speed = np.linalg.norm(np.diff(mu, axis=0), axis=1)  # 2.4 px/frame
    vel = np.gradient(mu, axis=0)
    errors, aheads = [], []
    for tr in trails:
        ts = np.arange(tr.t0, tr.t1 + 1)
        step = np.linalg.norm(np.diff(tr.points, axis=0), axis=1)
        # a link snaps to the nearest sample: at most half a spacing off the feature's own motion
        assert (np.abs(step - speed[ts[:-1]]) <= spacing / 2).all()
        errors.append(step - speed[ts[:-1]])
        ahead = ((tr.points - mu[ts]) * vel[ts]).sum(1) / np.linalg.norm(vel[ts], axis=1)
        assert (ahead < 0.15 * 24.0 * ft.lcat[ts, 0]).all()  # the trailing side, not the front
        aheads.append(ahead / ft.lcat[ts, 0])
        for i in (0, len(ts) // 2, len(ts) - 1):  # each point is a trailing boundary sample of its frame
            e = feature_edge(ft, int(ts[i]), spacing=spacing, min_speed=0.5)
            k = int(np.argmin(np.linalg.norm(e.points - tr.points[i], axis=1)))
            assert np.linalg.norm(e.points[k] - tr.points[i]) < 1e-9 and e.trailing[k]
            assert tr.curvature[i] == e.curvature[k] and tr.hull_dist[i] == e.hull_dist[k]
    assert np.median(np.abs(np.concatenate(errors))) < 0.3 * speed.mean()
    assert np.mean(np.concatenate(aheads)) < -0.4 * 16.0  # mostly well behind the centroid


def test_feature_at_rest_gives_no_trails():
    c = np.array([60.0, 60.0])
    ft = translating(circle(c, 20.0), c, (0.0, 0.0), 10)
    assert correspondence_trails(ft) == []
    slow = translating(circle(c, 20.0), c, (0.3, 0.0), 10)  # below min_speed = 0.5
    assert correspondence_trails(slow) == []
    assert len(correspondence_trails(slow, min_speed=0.2)) > 5


def test_trails_end_when_the_feature_stops_and_min_length_filters():
    c = np.array([60.0, 60.0])
    x = np.minimum(np.arange(10), 4) * 3.0  # moves 3 px/frame for frames 0..4, then rests
    mu = np.stack([c[0] + x, np.full(10, c[1])], 1)
    ft = track(circle(c, 20.0), lcat_about(c, np.ones(10), np.zeros(10), mu))
    trails = correspondence_trails(ft, min_length=3)
    assert len(trails) > 5
    assert {(tr.t0, tr.t1) for tr in trails} == {(0, 4)}  # centroid speed 1.5 at t = 4, 0 at t = 5
    assert len(correspondence_trails(ft, min_length=5)) == len(trails)
    assert correspondence_trails(ft, min_length=6) == []


def test_occluded_frames_use_the_interpolated_lcat():
    c = np.array([80.0, 80.0])
    base = translating(circle(c, 20.0), c, (2.0, 1.0), 15)
    occluded = np.zeros(15, bool)
    occluded[5:9] = True
    hidden = track(base.contour_ref, base.lcat, occluded=occluded)
    a, b = correspondence_trails(base), correspondence_trails(hidden)
    assert len(a) == len(b) > 5 and max(len(tr.points) for tr in b) == 15
    for x, y in zip(a, b):
        assert x.t0 == y.t0 and np.array_equal(x.points, y.points)


def test_deterministic_and_sorted():
    ft, _ = arc_track()
    a, b = correspondence_trails(ft), correspondence_trails(ft)
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert x.t0 == y.t0 and x.feature == y.feature
        for f in ("points", "curvature", "hull_dist"):
            assert np.array_equal(getattr(x, f), getattr(y, f))
    keys = [(tr.t0, tr.points[0, 0], tr.points[0, 1]) for tr in a]
    assert keys == sorted(keys)
    for tr in a:
        assert tr.points.dtype == np.float64 and tr.points.shape == (tr.t1 - tr.t0 + 1, 2)
        assert tr.curvature.shape == tr.hull_dist.shape == (len(tr.points),)
        assert (tr.hull_dist >= 0).all()


def test_clip_trails_collects_every_feature():
    arc, _ = arc_track()
    c = np.array([300.0, 60.0])
    line = translating(circle(c, 15.0), c, (-2.0, 0.5), 60)
    line = track(line.contour_ref, line.lcat, name="line")
    tracks = TrackSet(30.0, 640, 480, np.repeat(np.eye(3)[None], 60, 0), {"line": line, "arc": arc})
    out = clip_trails(tracks)
    assert isinstance(out, TrailSet) and out.frames == 60
    per = {name: correspondence_trails(ft) for name, ft in tracks.features.items()}
    assert len(out.trails) == len(per["line"]) + len(per["arc"])
    assert {tr.feature for tr in out.trails} == {"line", "arc"}
    keys = [(tr.t0, tr.points[0, 0], tr.points[0, 1], tr.feature) for tr in out.trails]
    assert keys == sorted(keys)


def test_three_hundred_frames_four_features_give_many_trails_the_same_each_time():
    frames = 300
    t = np.arange(frames)
    feats = {}
    for k in range(4):
        c = np.array([100.0 + 80 * k, 120.0])
        mu = c + np.stack([2.0 * t + 10 * np.sin(t / 20), 20 * np.cos(t / 30)], 1)
        lcat = lcat_about(c, 1 + 0.3 * np.sin(t / 50), 0.01 * t, mu)
        feats[f"f{k}"] = track(circle(c, 30.0 + 5 * k, n=64), lcat, name=f"f{k}")
    tracks = TrackSet(30.0, 640, 480, np.repeat(np.eye(3)[None], frames, 0), feats)
    out, again = clip_trails(tracks), clip_trails(tracks)
    assert len(out.trails) > 100
    # the same tracks give the same trails (its speed is for bench/, not a wall-clock assert here)
    assert len(again.trails) == len(out.trails)
    for a, b in zip(out.trails, again.trails, strict=True):
        np.testing.assert_array_equal(np.asarray(a.points), np.asarray(b.points))


def wobbling_box(seed: int, speed: float = 0.65, frames: int = 300, wobble: float = 0.05) -> FeatureTrack:
    """A long box drifting slowly along x, its tracked centroid wobbling by ``wobble`` px."""
    rng = np.random.default_rng(seed)
    c = np.array([100.0, 120.0])
    ref = (np.array([[-28.8, -7.2], [28.8, -7.2], [28.8, 7.2], [-28.8, 7.2]]) @ np.array(
        [[np.cos(0.2), np.sin(0.2)], [-np.sin(0.2), np.cos(0.2)]]) + c).astype(np.float32)
    t = np.arange(frames)[:, None]
    mu = c + t * np.array([speed, 0.1 * speed]) + rng.normal(0.0, wobble, (frames, 2))
    return track(ref, lcat_about(c, np.ones(frames), rng.normal(0.0, 2e-4, frames), mu))


@pytest.mark.parametrize("seed", range(4))
def test_slow_wobbling_feature_trails_step_evenly(seed):
    """The motion direction is measured over a chord of a few px: a 0.05 px wobble of the centroid
    of a 0.65 px/frame motion no longer slides the samples along the contour (it made trail steps
    range from 0.3 to 3.7 px, which cut the trails into hundreds of short sections)."""
    ft = wobbling_box(seed)
    trails = correspondence_trails(ft)
    long = [tr for tr in trails if len(tr.points) >= 250]
    steps = [np.linalg.norm(np.diff(tr.points, axis=0), axis=1) for tr in long]
    assert len(steps) >= 4
    assert all(abs(np.median(s) - 0.65) < 0.1 and s.std() < 0.35 for s in steps)
    assert sum(s.std() < 0.15 for s in steps) >= 4
