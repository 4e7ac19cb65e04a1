"""Greedy smooth-section segmentation against synthetic trails with known motion."""

from __future__ import annotations


import numpy as np
import pytest

from mcflow.cues.conics import ellipse_distance, parabola_distance
from mcflow.cues.model import Trail, TrailSet
from mcflow.cues.sections import segment_trails, smooth_sections


def trail(points, t0=0, feature="ball"):
    points = np.asarray(points, np.float64)
    n = len(points)
    return Trail(feature, t0, points, np.linspace(0.01, 0.02, n), np.linspace(0.0, 3.0, n))


def bounce_points(n=61, bounce=30, noise=0.2, seed=0):
    """A ball moving right at 3 px/frame; gravity 0.5 px/frame^2 pulls it down the screen (+y);
    it lands at frame ``bounce`` at 10 px/frame and leaves at 8 px/frame."""
    k = np.arange(n, dtype=np.float64)
    tau1, tau2 = k - bounce + 40, k - bounce
    h = np.where(k <= bounce, 10 * tau1 - 0.25 * tau1**2, 8 * tau2 - 0.25 * tau2**2)
    pts = np.stack([20 + 3 * k, 300 - h], 1)
    return pts + np.random.default_rng(seed).normal(0, noise, pts.shape)


def circle_points(n=60, radius=40.0, omega=0.08, noise=0.2, seed=2):
    k = np.arange(n)
    pts = np.stack([200 + radius * np.cos(omega * k + 0.5), 150 + radius * np.sin(omega * k + 0.5)], 1)
    return pts + np.random.default_rng(seed).normal(0, noise, pts.shape)


def check_section_tables(sec, tr, tolerance=1.0):
    """g, G, the attribute slices and the residual of one section, as SmoothSection documents them."""
    i0, i1 = sec.t0 - tr.t0, sec.t1 - tr.t0
    np.testing.assert_array_equal(sec.points, tr.points[i0 : i1 + 1])
    np.testing.assert_array_equal(sec.curvature, tr.curvature[i0 : i1 + 1])
    np.testing.assert_array_equal(sec.hull_dist, tr.hull_dist[i0 : i1 + 1])
    assert sec.feature == tr.feature and len(sec.s) == len(sec.points) == sec.t1 - sec.t0 + 1
    assert sec.s[0] == 0.0 and sec.s[-1] == 1.0 and np.all(np.diff(sec.s) >= 0)
    ts = np.arange(sec.t0, sec.t1 + 1)
    np.testing.assert_allclose(sec.g(ts), sec.s)
    # G(g(t)) is where the model puts the feature at t: within tolerance of the data point
    assert np.linalg.norm(sec.G(sec.g(ts)) - sec.points, axis=1).max() < tolerance
    np.testing.assert_allclose(sec.g_inv(sec.g(ts)), ts, atol=1e-6)
    dist = (ellipse_distance if sec.kind == "ellipse" else parabola_distance)(sec.params, sec.points)
    assert sec.residual == pytest.approx(np.sqrt(np.mean(dist**2)), rel=1e-9)
    assert sec.residual < tolerance and dist.max() < 3 * tolerance
    steps = np.linalg.norm(np.diff(sec.curve, axis=0), axis=1)
    assert steps.std() < 0.02 * steps.mean()


def test_bounce_splits_at_the_bounce_into_two_downward_parabolas():
    tr = trail(bounce_points(), t0=100)
    secs = smooth_sections(tr, 3)
    assert len(secs) == 2
    first, second = secs
    assert first.t0 == 100 and second.t1 == 160
    assert abs(first.t1 - 130) <= 1
    assert second.t0 == first.t1  # the break point is shared
    for sec in secs:
        assert sec.kind == "parabola" and sec.trail == 3
        phi, c2 = sec.params[2], sec.params[5]
        # the arc opens down the screen: the normal on the concave side points along +y
        assert np.sign(c2) * np.cos(phi) > 0.9
        # travel (rightward) runs along +x'
        assert np.cos(phi) > 0.99 and c2 > 0
        assert abs(abs(c2) - 0.25 / 9) < 0.1 * 0.25 / 9  # y = g/2 (x / vx)^2: c2 = 0.25 / 3^2
        assert sec.residual < 0.3
        check_section_tables(sec, tr)


@pytest.mark.parametrize("bounce", [20, 27, 33])
def test_bounce_found_within_one_frame_wherever_it_is(bounce):
    for seed in range(3):
        secs = smooth_sections(trail(bounce_points(n=bounce + 28, bounce=bounce, seed=seed)), 0)
        assert len(secs) == 2
        assert abs(secs[0].t1 - bounce) <= 1


def test_circular_motion_is_one_ellipse_section():
    tr = trail(circle_points(), t0=5)
    secs = smooth_sections(tr, 0)
    assert len(secs) == 1
    (sec,) = secs
    assert sec.kind == "ellipse" and (sec.t0, sec.t1) == (5, 64)
    cx, cy, a, b, _ = sec.params
    assert np.hypot(cx - 200, cy - 150) < 0.5
    assert abs(a / 40 - 1) < 0.02 and abs(b / 40 - 1) < 0.02
    # 59 frames at 0.08 rad/frame: G covers the travelled arc, not the short way round
    assert sec.length == pytest.approx(40 * 0.08 * 59, rel=0.02)
    assert sec.speed == pytest.approx(3.2, rel=0.02)
    check_section_tables(sec, tr)


def test_more_than_one_turn_keeps_g_in_order():
    tr = trail(circle_points(n=120))  # 9.5 rad: G runs round the ellipse one and a half times
    (sec,) = smooth_sections(tr, 0)
    assert sec.kind == "ellipse" and (sec.t0, sec.t1) == (0, 119)
    assert sec.length == pytest.approx(40 * 0.08 * 119, rel=0.02)
    np.testing.assert_allclose(np.diff(sec.s), 1 / 119, atol=0.01)  # constant angular speed
    check_section_tables(sec, tr)


def test_slowing_trail_ends_where_speed_drops_below_min_speed():
    k = np.arange(70, dtype=np.float64)
    x = 32 * (1 - np.exp(-k / 8))  # speed 4 exp(-k / 8): 0.5 px/frame at k = 8 ln 8 = 16.6
    pts = np.stack([50 + 0.8 * x, 80 + 0.6 * x], 1) + np.random.default_rng(4).normal(0, 0.2, (70, 2))
    tr = trail(pts)
    secs = smooth_sections(tr, 0, min_speed=0.5)
    assert len(secs) == 1  # the crawl to a stop makes no section
    (sec,) = secs
    assert sec.t0 == 0 and abs(sec.t1 - 8 * np.log(8)) <= 2
    assert sec.kind == "parabola" and abs(sec.params[5]) * (0.5 * np.ptp(x[:17])) ** 2 < 0.5  # flat
    check_section_tables(sec, tr)
    # a lower threshold lets the section run on
    assert smooth_sections(tr, 0, min_speed=0.2)[0].t1 > sec.t1 + 3


def test_straight_line_is_one_flat_parabola():
    k = np.arange(50, dtype=np.float64)
    pts = np.stack([10 + 2.5 * k, 200 - 1.5 * k], 1) + np.random.default_rng(8).normal(0, 0.2, (50, 2))
    tr = trail(pts)
    (sec,) = smooth_sections(tr, 0)
    assert sec.kind == "parabola" and (sec.t0, sec.t1) == (0, 49)
    assert abs(sec.params[5]) * 60**2 < 0.2
    assert sec.residual < 0.25
    check_section_tables(sec, tr)


def test_corner_splits_and_still_or_short_trails_make_no_section():
    k = np.arange(30, dtype=np.float64)
    leg1 = np.stack([10 + 3 * k, 50 + 0 * k], 1)
    leg2 = leg1[-1] + np.stack([0 * k[1:], 3 * k[1:]], 1)
    rng = np.random.default_rng(9)
    pts = np.concatenate([leg1, leg2]) + rng.normal(0, 0.2, (59, 2))
    secs = smooth_sections(trail(pts), 0)
    assert len(secs) == 2 and abs(secs[0].t1 - 29) <= 1
    still = trail(np.full((40, 2), 7.0) + rng.normal(0, 0.2, (40, 2)))
    assert smooth_sections(still, 0) == []
    assert smooth_sections(trail(bounce_points()[:4]), 0) == []


def test_segment_trails_collects_all_trails_in_order():
    trails = TrailSet(
        frames=200,
        trails=(trail(bounce_points(), t0=10), trail(bounce_points()[:3], t0=0), trail(circle_points(), t0=40)),
    )
    out = segment_trails(trails)
    assert out.frames == 200
    assert [(s.trail, s.kind) for s in out.sections] == [(0, "parabola"), (0, "parabola"), (2, "ellipse")]
    assert [s.t0 for s in out.sections] == sorted(s.t0 for s in out.sections)
    again = segment_trails(trails)
    for s1, s2 in zip(out.sections, again.sections, strict=True):
        np.testing.assert_array_equal(s1.curve, s2.curve)
        np.testing.assert_array_equal(s1.params, s2.params)
        np.testing.assert_array_equal(s1.s, s2.s)


def test_bad_parameters_are_rejected():
    tr = trail(bounce_points())
    with pytest.raises(ValueError, match="tolerance"):
        smooth_sections(tr, 0, tolerance=0.0)
    with pytest.raises(ValueError, match="min_frames"):
        smooth_sections(tr, 0, min_frames=1)


def test_a_300_point_trail_of_two_bounces_is_three_parabolas():
    # a ball bouncing twice in 300 frames (arcs of 160, 96 and 58 frames)
    k = np.arange(300, dtype=np.float64)
    h = np.zeros(300)
    t_land, v = 0.0, 12.0
    for _ in range(6):
        dur = v / 0.075
        on = (k >= t_land) & (k <= t_land + dur)
        h[on] = v * (k[on] - t_land) - 0.075 * (k[on] - t_land) ** 2
        t_land, v = t_land + dur, 0.6 * v
    pts = np.stack([10 + 1.5 * k, 400 - h], 1) + np.random.default_rng(6).normal(0, 0.2, (300, 2))
    tr = trail(pts)
    secs = smooth_sections(tr, 0)
    assert [s.kind for s in secs] == ["parabola"] * 3
    assert [s.t0 for s in secs] == [0, secs[0].t1, secs[1].t1]  # shared break points
    assert abs(secs[0].t1 - 160) <= 1 and abs(secs[1].t1 - 256) <= 1 and secs[2].t1 == 299



def curve_length(sec) -> float:
    return float(np.linalg.norm(np.diff(np.asarray(sec.curve), axis=0), axis=1).sum())


def assert_curves_follow_the_motion(secs):
    for s in secs:
        path = float(np.linalg.norm(np.diff(s.points, axis=0), axis=1).sum())
        assert curve_length(s) <= 1.5 * path + 6.0 * len(s.points), (s.kind, s.params, s.t0, s.t1)


# Seven tracked points of a slowly drifting box corner (synthetic crossing clip, 600 frames, pan):
# 1-px jitter on a 0.6 px/frame drift. The precise ellipse refit of this window is a needle
# (a = 61 000 px, b = 0.57 px) whose two sides straddle the points; its arc from the first to the
# last foot ran 241 628 px round the tip, and the H-filter's overlap measure needed 17 GB for it.
NEEDLE_WINDOW = [[234.43, 223.03], [236.05, 220.25], [233.06, 223.46], [229.49, 225.51],
                 [229.78, 224.34], [229.41, 224.1], [228.19, 224.94]]


def test_a_window_that_refits_to_a_needle_keeps_the_fit_it_grew_by():
    secs = smooth_sections(trail(NEEDLE_WINDOW), 0, tolerance=1.0, min_speed=0.5, min_frames=3)
    assert len(secs) == 1
    assert_curves_follow_the_motion(secs)


@pytest.mark.parametrize("seed", range(8))
def test_jittery_slow_trail_gets_curves_as_long_as_its_motion(seed):
    """A slow drift under tracking jitter: a section's curve is the motion it describes."""
    rng = np.random.default_rng(seed)
    k = np.arange(200, dtype=np.float64)
    pts = np.stack([260 - 0.8 * k, 222 + 0.05 * k], 1) + rng.normal(0, 1.2, (200, 2))
    secs = smooth_sections(trail(pts), 0, tolerance=1.0, min_speed=0.5, min_frames=3)
    assert secs
    assert_curves_follow_the_motion(secs)


@pytest.mark.parametrize("seed", range(6))
def test_slow_steady_motion_is_a_few_long_sections_not_hundreds(seed):
    """0.65 px/frame under 0.15 px of jitter: over two frames the jitter made the motion look
    slower than min_speed = 0.5 now and then, cutting a 300-frame drift into dozens of sections;
    measured over a chord of a few px it stays one motion."""
    rng = np.random.default_rng(seed)
    k = np.arange(300, dtype=np.float64)
    pts = np.stack([500 - 0.65 * k, 170 + 0.1 * k], 1) + rng.normal(0, 0.15, (300, 2))
    secs = smooth_sections(trail(pts), 0, tolerance=1.0, min_speed=0.5, min_frames=3)
    assert 1 <= len(secs) <= 3
    assert sum(s.t1 - s.t0 for s in secs) >= 295
    assert_curves_follow_the_motion(secs)


def test_slow_motion_that_stops_still_ends_within_the_chord():
    """The longer chord of slow motion does not carry a section far into a stop."""
    rng = np.random.default_rng(3)
    k = np.arange(200, dtype=np.float64)
    x = 0.8 * np.minimum(k, 120)  # 0.8 px/frame, at rest from frame 120
    pts = np.stack([100 + x, 90 + 0.2 * x], 1) + rng.normal(0, 0.15, (200, 2))
    secs = smooth_sections(trail(pts), 0, tolerance=1.0, min_speed=0.5, min_frames=3)
    assert secs and secs[0].t0 == 0
    assert abs(max(s.t1 for s in secs) - 120) <= 4
