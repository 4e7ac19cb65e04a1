"""Deformation bases and cues (paper Sec. 4.2, Eq. 4-9) against known geometry."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mcflow.cues.deform_basis import collision_basis, curvilinear_basis
from mcflow.cues.squash import (blend, collision_weight, drag, impact_squash, lag, squash_stretch,
                                stretch_factor)


def _polygon_area(p: np.ndarray) -> float:
    x, y = p[:, 0], p[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def _disc(centre, radius: float, n: int = 256) -> np.ndarray:
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.c_[centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a)]


def _arc_path(frames: int = 60, radius: float = 200.0, rate: float = 0.04):
    t = np.arange(float(frames))
    return np.c_[320 + radius * np.cos(rate * t), 240 + radius * np.sin(rate * t)], np.ones(frames, bool)


@settings(max_examples=40, deadline=None)
@given(st.floats(-60, 60), st.floats(-60, 60), st.floats(0.05, 0.2), st.integers(8, 50))
def test_the_basis_round_trips_and_measures_arc_and_offset(dx, dy, rate, t):
    path, valid = _arc_path(rate=rate / 4)
    basis = curvilinear_basis(path, valid, float(t), half_window=5)
    x = path[t] + np.array([[dx, dy]])
    rs = basis.to_basis(x)
    assert np.allclose(basis.to_world(rs), x, atol=1e-6)
    # on a circle: the basis is the circle itself; s is the distance from it (inwards positive), r
    # the arc from the centroid (the window is fitted with a second-order path: nearly exact)
    assert 1.0 / basis.curvature == pytest.approx(200.0, rel=0.02)
    d = np.hypot(*(x[0] - (320, 240)))
    angle = np.arctan2(x[0, 1] - 240, x[0, 0] - 320) - rate / 4 * t
    assert abs(rs[0, 1] - (200.0 - d)) < 0.2
    assert abs(rs[0, 0] - 200.0 * angle) < 0.3
    # the curvature is held so the arc's centre stays three feature radii away
    held = curvilinear_basis(path, valid, float(t), half_window=5, radius=100.0)
    assert held.curvature == pytest.approx(1.0 / 300.0)


def test_the_basis_stops_at_a_collision_and_goes_on_straight():
    t = np.arange(30.0)
    v = np.where(t < 15, 10.0 * (t - 15), -8.0 * (t - 15))           # a V: down, then up
    path = np.c_[3.0 * t, 100 + v]
    valid = np.ones(30, bool)
    basis = curvilinear_basis(path, valid, 12.0, half_window=6, hi=15.0)
    # the fitted path before the collision is the straight incoming line, continued past it
    rs = basis.to_basis(np.array([[3.0 * 18, 100 + 10.0 * 3]]))
    assert abs(rs[0, 1]) < 1e-6 and rs[0, 0] == pytest.approx(np.hypot(3, 10) * 6, rel=1e-6)
    assert basis.speed == pytest.approx(np.hypot(3, 10), rel=1e-6)
    assert curvilinear_basis(path, np.zeros(30, bool), 12.0) is None


def test_stretch_eases_from_one_at_rest_to_one_plus_k():
    assert stretch_factor(0.0, 0.6, 3, 25) == 1.0
    assert stretch_factor(3.0, 0.6, 3, 25) == 1.0
    assert stretch_factor(14.0, 0.6, 3, 25) == pytest.approx(1.3)
    assert stretch_factor(25.0, 0.6, 3, 25) == pytest.approx(1.6)
    assert stretch_factor(99.0, 0.6, 3, 25) == pytest.approx(1.6)
    ks = [stretch_factor(v, 0.6, 3, 25) for v in np.linspace(0, 30, 61)]
    assert all(b >= a for a, b in zip(ks, ks[1:]))


@pytest.mark.parametrize("k", [1.0, 1.3, 1.8])
def test_squash_and_stretch_keeps_the_area_and_bends_along_the_arc(k):
    path, valid = _arc_path(rate=0.05)
    t = 30
    basis = curvilinear_basis(path, valid, float(t), half_window=5)
    disc = _disc(path[t], 30.0)
    out = squash_stretch(disc, basis, k)
    assert _polygon_area(out) == pytest.approx(_polygon_area(disc), rel=0.02)
    # the midline (s = 0) stays on the arc: the deformed outline's points at s = 0 lie on the circle
    rs = basis.to_basis(disc)
    mid = np.c_[np.linspace(-25, 25, 51), np.zeros(51)]
    moved = basis.to_world(mid * [k, 1 / k])
    assert np.max(np.abs(np.hypot(*(moved - (320, 240)).T) - 200.0)) < 1.0
    # the outline is stretched along the arc by k and squashed across by 1/k
    new = basis.to_basis(out)
    assert np.allclose(new, rs * [k, 1 / k], atol=1e-6)


def test_at_rest_nothing_moves():
    path = np.tile([[100.0, 80.0]], (20, 1))
    basis = curvilinear_basis(path, np.ones(20, bool), 10.0)
    disc = _disc((100, 80), 12)
    k = stretch_factor(basis.speed, 0.6, 3, 25)
    assert k == 1.0
    assert np.allclose(squash_stretch(disc, basis, k), disc, atol=1e-9)


def test_at_impact_the_feature_squashes_against_the_plane():
    floor = 300.0
    radius = 20.0
    cb = collision_basis((150.0, floor - radius), (0.0, -1.0), radius)
    assert np.allclose(cb.origin, (150.0, floor))
    disc = _disc((152.0, floor - radius - 3.0), radius)           # 3 px above the floor, just before impact
    k = 1.5
    out = impact_squash(disc, cb, k)
    assert out[:, 1].max() == pytest.approx(floor, abs=1e-9)     # its edge touches the plane (y down)
    height = out[:, 1].max() - out[:, 1].min()
    width = out[:, 0].max() - out[:, 0].min()
    assert height == pytest.approx(2 * radius / k, rel=1e-3) and width == pytest.approx(2 * radius * k, rel=1e-3)
    assert _polygon_area(out) == pytest.approx(_polygon_area(disc), rel=1e-6)
    # Eq. (8): all collision at the impact, none from s D on, a sine ease between
    assert collision_weight(0.0, radius, 1.5) == 0.0
    assert collision_weight(1.5 * radius, radius, 1.5) == 1.0 and collision_weight(99, radius, 1.5) == 1.0
    assert collision_weight(0.75 * radius, radius, 1.5) == pytest.approx(np.sin(np.pi / 4))
    assert np.allclose(blend(disc, out, 0.0), out) and np.allclose(blend(disc, out, 1.0), disc)


@settings(max_examples=40, deadline=None)
@given(st.floats(-40, 40), st.floats(0.5, 40), st.floats(0.3, 4))
def test_the_lag_is_eq_9(rate, mass, rigidity):
    got = lag(np.array([rate]), mass, rigidity)[0]
    want = mass * ((2 / np.pi) * np.arctan(abs(rate))) ** rigidity * np.sign(rate)
    assert got == pytest.approx(want, rel=1e-12, abs=1e-12)
    assert abs(got) <= mass


def test_drag_trails_and_inertia_runs_on_along_the_path():
    t = np.arange(40.0)
    path = np.c_[50 + 6.0 * t, 200 + 0 * t]                       # moving right at 6 px/frame
    basis = curvilinear_basis(path, np.ones(40, bool), 20.0)
    disc = _disc(path[20], 15)
    fast = np.tile([6.0, 0.0], (len(disc), 1))
    fast[disc[:, 0] < path[20, 0]] = (9.0, 0.0)                     # the trailing half moves faster (a swing)
    mass, rigidity = 10.0, 2.0
    out = drag(disc, fast, basis, mass, rigidity)
    expect = mass * ((2 / np.pi) * np.arctan(fast[:, 0])) ** rigidity
    assert np.allclose(disc[:, 0] - out[:, 0], expect, rtol=1e-6)  # every point moved back by Eq. 9
    assert np.allclose(out[:, 1], disc[:, 1])
    stopping = np.tile([-2.0, 0.0], (len(disc), 1))                 # decelerating: the acceleration points back
    on = drag(disc, stopping, basis, mass, rigidity)                # inertia: the acceleration for the rate
    assert np.allclose(on[:, 0] - disc[:, 0], mass * ((2 / np.pi) * np.arctan(2.0)) ** rigidity)  # runs on


@pytest.mark.parametrize("mode", ["drag", "inertia"])
def test_a_feature_that_starts_and_stops_lags_or_runs_on_as_eq_9_says(mode):
    """A disc tracked along a straight path that eases in and out (smoothstep over 40 frames):
    every point is moved along the path by Eq. (9) of its rate, against it; drag trails the motion
    throughout, inertia makes the starting disc lag and the stopping one overshoot."""
    from mcflow.cues.deform import FeatureMotion, frame_mapping
    from mcflow.cues.options import DeformStyle

    from .builders import circle_track

    n, dist = 41, 240.0
    u = np.arange(n) / (n - 1)
    path = np.c_[40 + dist * (3 * u ** 2 - 2 * u ** 3), 100 + 0 * u]
    ft = circle_track(path, radius=15.0)
    mass, rigidity = 10.0, 1.5
    style = DeformStyle(mode, 0.5, 3.0, 25.0, 1.5, mass, rigidity)
    motion = FeatureMotion.of(ft)
    seen = {"start": 0, "stop": 0}
    for t in range(2, n - 2):
        velocity = dist * (6 * u[t] - 6 * u[t] ** 2) / (n - 1)           # px/frame, analytic
        accel = dist * (6 - 12 * u[t]) / (n - 1) ** 2                    # px/frame^2
        if velocity < 0.5:
            continue
        contour = ft.contour(t).astype(np.float64)
        moved = frame_mapping(ft, np.eye(3), t, motion, style)
        offset = moved(contour) - contour
        rate = velocity if mode == "drag" else accel
        want = -mass * ((2 / np.pi) * np.arctan(abs(rate))) ** rigidity * np.sign(rate)
        assert np.allclose(offset[:, 1], 0.0, atol=1e-6), "the offset is along the path"
        assert np.all(np.abs(offset[:, 0] - want) <= 0.1 * abs(want) + 1e-6), (t, offset[:, 0].mean(), want)
        if mode == "drag":
            assert np.all(offset[:, 0] < 0), "drag trails the motion"
        elif accel > 0.05:
            seen["start"] += 1
            assert np.all(offset[:, 0] < 0), "a starting feature's points lag"
        elif accel < -0.05:
            seen["stop"] += 1
            assert np.all(offset[:, 0] > 0), "a stopping feature's points run on"
    if mode == "inertia":
        assert seen["start"] >= 10 and seen["stop"] >= 10
