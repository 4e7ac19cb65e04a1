"""Conic fits, distances and arc-length tabulation against analytic ground truth."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from mcflow.cues.conics import ellipse_distance, fit_ellipse, fit_parabola, parabola_distance
from mcflow.cues.curves import curve_between, project


def ellipse_at(params, th):
    """Points of an ellipse at eccentric angles ``th``, and the unit outward normals there."""
    cx, cy, a, b, phi = params
    c, s = np.cos(phi), np.sin(phi)
    u, v = a * np.cos(th), b * np.sin(th)
    nu, nv = b * np.cos(th), a * np.sin(th)
    norm = np.hypot(nu, nv)
    pts = np.stack([cx + c * u - s * v, cy + s * u + c * v], 1)
    nrm = np.stack([c * nu - s * nv, s * nu + c * nv], 1) / norm[:, None]
    return pts, nrm


def parabola_at(params, x):
    """Points of a parabola at frame abscissae ``x``, and unit normals (towards +y')."""
    ox, oy, phi, c0, c1, c2 = params
    c, s = np.cos(phi), np.sin(phi)
    y = c0 + c1 * x + c2 * x * x
    m = c1 + 2 * c2 * x
    pts = np.stack([ox + c * x - s * y, oy + s * x + c * y], 1)
    nu, nv = -m / np.hypot(1, m), 1 / np.hypot(1, m)
    return pts, np.stack([c * nu - s * nv, s * nu + c * nv], 1)


def brute_distance(curve_pts, pts):
    """Distance to the nearest of densely sampled curve points (spacing ~1e-3 px)."""
    return cKDTree(curve_pts).query(pts)[0]


def angle_diff_mod_pi(a, b):
    d = (a - b) % np.pi
    return min(d, np.pi - d)


# the centre of a 120 degree arc is only weakly determined: ~0.6 px (1 sigma) with 300 points at
# 0.3 px noise, intrinsically (the orthogonal least-squares optimum); 3000 points bring it to 0.2
@pytest.mark.parametrize(
    "truth, start, span, n",
    [
        ((320.0, 240.0, 100.0, 60.0, 0.7), 0.3, 2 * np.pi / 3, 3000),
        ((150.0, 90.0, 45.0, 30.0, 2.5), -2.0, 2 * np.pi / 3, 3000),
        ((320.0, 240.0, 100.0, 60.0, 0.7), 0.0, 2 * np.pi, 300),
        ((80.0, 60.0, 30.0, 29.5, 1.0), 0.0, 2 * np.pi, 300),
    ],
)
def test_fit_ellipse_recovers_known_ellipse(truth, start, span, n):
    rng = np.random.default_rng(7)
    pts, _ = ellipse_at(truth, np.linspace(start, start + span, n, endpoint=span < 2 * np.pi))
    noisy = pts + rng.normal(0.0, 0.3, pts.shape)
    cx, cy, a, b, phi = fit_ellipse(noisy)
    assert np.hypot(cx - truth[0], cy - truth[1]) < 1.0
    assert a >= b > 0
    assert abs(a / truth[2] - 1) < 0.02 and abs(b / truth[3] - 1) < 0.02
    if truth[3] / truth[2] < 0.9:  # the axis direction of a near-circle is arbitrary
        assert np.degrees(angle_diff_mod_pi(phi, truth[4])) < 2.0
    rms = np.sqrt(np.mean(ellipse_distance((cx, cy, a, b, phi), noisy) ** 2))
    assert 0.25 < rms < 0.32  # the fit leaves the noise, and no more


def test_refinement_removes_direct_fit_bias():
    rng = np.random.default_rng(3)
    truth = (200.0, 150.0, 80.0, 40.0, 0.7)
    pts, _ = ellipse_at(truth, np.linspace(0.3, 0.3 + 2 * np.pi / 3, 400))
    noisy = pts + rng.normal(0.0, 0.3, pts.shape)
    direct, refined = fit_ellipse(noisy, refine=False), fit_ellipse(noisy)
    sse = [np.sum(ellipse_distance(e, noisy) ** 2) for e in (direct, refined)]
    assert sse[1] < sse[0]
    assert abs(refined[3] / truth[3] - 1) < abs(direct[3] / truth[3] - 1)


def test_fit_ellipse_degenerate_cases():
    assert fit_ellipse(np.array([[0, 0], [1, 2], [3, 1], [4, 4.0]])) is None
    line = np.stack([np.linspace(0, 100, 20), 2 * np.linspace(0, 100, 20) + 5], 1)
    assert fit_ellipse(line) is None
    assert fit_ellipse(np.full((10, 2), 3.0)) is None


def test_ellipse_distance_at_known_normal_offsets():
    params = (100.0, 80.0, 60.0, 25.0, 0.4)
    th = np.linspace(0, 2 * np.pi, 37)
    on, nrm = ellipse_at(params, th)
    # inside, offsets stay below the smallest radius of curvature b^2 / a ~ 10.4 px
    for d in (0.0, 0.5, 3.0, 8.0, -0.5, -3.0, -8.0, 20.0):
        np.testing.assert_allclose(ellipse_distance(params, on + d * nrm), abs(d), atol=1e-6)


def test_ellipse_distance_matches_brute_force_everywhere():
    rng = np.random.default_rng(0)
    params = (0.0, 0.0, 50.0, 10.0, -0.3)
    dense, _ = ellipse_at(params, np.linspace(0, 2 * np.pi, 400_001))
    pts = rng.uniform(-70, 70, (300, 2))  # includes points near the centre and the evolute
    np.testing.assert_allclose(ellipse_distance(params, pts), brute_distance(dense, pts), atol=1e-3)


def test_fit_parabola_recovers_rotated_parabola():
    rng = np.random.default_rng(11)
    truth = (200.0, 100.0, 0.6, -5.0, 0.4, 0.02)
    # arcs round the vertex: on a short one-sided arc (30 degrees of turning) the free axis
    # direction trades against c2 and c2 is intrinsically uncertain by ~10 %
    for lo, hi in ((-60.0, 40.0), (-40.0, 60.0)):
        pts, _ = parabola_at(truth, np.linspace(lo, hi, 150))
        noisy = pts + rng.normal(0.0, 0.3, pts.shape)
        fit = fit_parabola(noisy)
        assert abs(fit[5] / truth[5] - 1) < 0.03
        assert abs(np.angle(np.exp(1j * (fit[2] - truth[2])))) < np.radians(2)
        rms = np.sqrt(np.mean(parabola_distance(fit, noisy) ** 2))
        assert 0.25 < rms < 0.32
        np.testing.assert_allclose(fit[:2], noisy.mean(0))


def test_fit_parabola_line_is_degenerate_parabola():
    rng = np.random.default_rng(5)
    t = np.linspace(0, 1, 120)
    pts = np.stack([30 + 180 * t, 200 - 90 * t], 1) + rng.normal(0.0, 0.3, (120, 2))
    fit = fit_parabola(pts)
    phi, c2 = fit[2], fit[5]
    half = 0.5 * np.hypot(180, 90)
    assert abs(c2) * half**2 < 0.1  # sagitta far below the noise
    assert abs(c2) < 1e-5
    rms = np.sqrt(np.mean(parabola_distance(fit, pts) ** 2))
    assert 0.25 < rms < 0.32
    # travel runs along +x'
    assert np.cos(phi) * 180 + np.sin(phi) * -90 > 0


def test_fit_parabola_degenerate_cases():
    assert fit_parabola(np.array([[0.0, 0.0], [1.0, 1.0]])) is None
    assert fit_parabola(np.full((8, 2), 4.0)) is None


def test_parabola_distance_at_known_normal_offsets():
    params = (50.0, 60.0, -0.8, 3.0, -0.5, 0.01)
    x = np.linspace(-150, 150, 41)
    on, nrm = parabola_at(params, x)
    # towards +y' the parabola is concave: stay inside the vertex radius 1 / (2 c2) = 50 px
    for d in (0.0, 0.4, 5.0, 30.0, -0.4, -5.0, -30.0, -200.0):
        np.testing.assert_allclose(parabola_distance(params, on + d * nrm), abs(d), atol=1e-6)


@pytest.mark.parametrize("c2", [0.03, 1e-7, 0.0])
def test_parabola_distance_matches_brute_force(c2):
    rng = np.random.default_rng(1)
    params = (0.0, 0.0, 0.3, 1.0, 0.2, c2)
    dense, _ = parabola_at(params, np.linspace(-400, 400, 1_600_001))
    pts = rng.uniform(-60, 60, (300, 2))
    np.testing.assert_allclose(parabola_distance(params, pts), brute_distance(dense, pts), atol=1e-3)


def test_project_arc_positions_follow_travel():
    params = (0.0, 0.0, 40.0, 20.0, 0.0)
    th = np.linspace(1.0, -2.0, 50)  # clockwise in eccentric angle
    pts, _ = ellipse_at(params, th)
    dist, arc, heading = project("ellipse", params, pts)
    assert dist.max() < 1e-9 and arc[0] == 0
    assert np.all(np.diff(arc) > 0)
    np.testing.assert_allclose(arc[-1], np.linalg.norm(np.diff(pts, axis=0), axis=1).sum(), rtol=1e-3)
    # on a circle the tangent turns as fast as the angle
    th = np.linspace(0.0, 3.0, 20)
    _, _, heading = project("ellipse", (5.0, 5.0, 30.0, 30.0, 0.2), ellipse_at((5.0, 5.0, 30.0, 30.0, 0.2), th)[0])
    np.testing.assert_allclose(np.diff(heading), np.diff(th), atol=1e-9)
    par = (0.0, 0.0, 0.0, 0.0, 0.0, 0.02)
    p2, _ = parabola_at(par, np.array([-10.0, 0.0, 10.0, 5.0]))  # the last point goes back
    for fast in (False, True):
        _, arc, heading = project("parabola", par, p2, fast=fast)
        assert np.all(np.diff(arc[:3]) > 0) and arc[3] < arc[2] - 4
        np.testing.assert_allclose(heading, np.arctan(0.04 * np.array([-10.0, 0.0, 10.0, 5.0])), atol=1e-9)


def steps(curve):
    return np.linalg.norm(np.diff(curve, axis=0), axis=1)


def test_curve_between_ellipse_even_and_in_travel_direction():
    params = (100.0, 100.0, 50.0, 30.0, 0.3)
    rng = np.random.default_rng(4)
    # the data go the long way round, clockwise in eccentric angle: 300 degrees
    th = np.linspace(2.0, 2.0 - np.radians(300), 80)
    pts, _ = ellipse_at(params, th)
    data = pts + rng.normal(0, 0.2, pts.shape)
    curve = curve_between("ellipse", params, data[0], data[-1], 64, through=data)
    assert curve.shape == (64, 2)
    st_ = steps(curve)
    assert st_.std() < 0.02 * st_.mean()
    assert ellipse_distance(params, curve).max() < 1e-6
    dense, _ = ellipse_at(params, np.linspace(0, 2 * np.pi, 100_001))
    for end, point in ((curve[0], data[0]), (curve[-1], data[-1])):
        foot = dense[np.argmin(np.linalg.norm(dense - point, axis=1))]
        assert np.linalg.norm(end - foot) < 0.01
    arc_true = np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()
    assert abs(st_.sum() - arc_true) < 0.02 * arc_true
    # each sample is closest to the data of the matching stretch: the curve follows the travel
    nearest = np.argmin(np.linalg.norm(curve[:, None] - pts[None], axis=2), axis=1)
    assert np.all(np.diff(nearest) >= 0)
    # without the data, the shorter (60 degree) arc
    short = curve_between("ellipse", params, data[0], data[-1], 64)
    assert steps(short).sum() < 0.3 * arc_true


def test_curve_between_parabola_even_both_directions():
    params = (10.0, 20.0, 1.1, 2.0, -0.3, 0.015)
    pts, _ = parabola_at(params, np.linspace(-40, 80, 60))
    fwd = curve_between("parabola", params, pts[0], pts[-1], 50)
    back = curve_between("parabola", params, pts[-1], pts[0], 50)
    for c in (fwd, back):
        st_ = steps(c)
        assert st_.std() < 0.02 * st_.mean()
        assert parabola_distance(params, c).max() < 1e-6
    np.testing.assert_allclose(fwd[0], pts[0], atol=1e-6)
    np.testing.assert_allclose(fwd[-1], pts[-1], atol=1e-6)
    np.testing.assert_allclose(fwd, back[::-1], atol=0.05)
    # ends off the curve start at their feet
    off = curve_between("parabola", params, pts[5] + [0, 3.0], pts[40] + [2.0, 0], 32)
    for end, point in ((off[0], pts[5] + [0, 3.0]), (off[-1], pts[40] + [2.0, 0])):
        assert abs(np.linalg.norm(end - point) - parabola_distance(params, point[None])[0]) < 1e-6


def test_curve_between_rejects_unknown_kind():
    with pytest.raises(ValueError, match="unknown conic kind"):
        curve_between("hyperbola", (0, 0, 1, 1, 0), (0, 0), (1, 1))


@settings(max_examples=40, deadline=None)
@given(
    cx=st.floats(0, 600),
    cy=st.floats(0, 400),
    a=st.floats(15, 300),
    ratio=st.floats(0.25, 1.0),
    phi=st.floats(0, np.pi),
    start=st.floats(0, 2 * np.pi),
    span=st.floats(np.pi / 2, 2 * np.pi),
    n=st.integers(12, 120),
)
def test_property_noiseless_ellipse_fits_exactly(cx, cy, a, ratio, phi, start, span, n):
    pts, _ = ellipse_at((cx, cy, a, a * ratio, phi), np.linspace(start, start + span, n))
    fit = fit_ellipse(pts)
    assert fit is not None
    assert ellipse_distance(fit, pts).max() < 1e-3


@settings(max_examples=40, deadline=None)
@given(
    ox=st.floats(0, 600),
    oy=st.floats(0, 400),
    phi=st.floats(-np.pi, np.pi),
    c0=st.floats(-50, 50),
    c1=st.floats(-1.5, 1.5),
    c2=st.floats(0.002, 0.05) | st.floats(-0.05, -0.002),
    lo=st.floats(-100, 50),
    width=st.floats(30, 200),
    n=st.integers(8, 120),
)
def test_property_noiseless_parabola_fits_exactly(ox, oy, phi, c0, c1, c2, lo, width, n):
    pts, _ = parabola_at((ox, oy, phi, c0, c1, c2), np.linspace(lo, lo + width, n))
    fit = fit_parabola(pts)
    assert fit is not None
    assert parabola_distance(fit, pts).max() < 1e-3
