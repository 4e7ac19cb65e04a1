"""The chord velocity that trails and sections measure motion with."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mcflow.cues.speed import chord_velocity


@settings(max_examples=60, deadline=None)
@given(st.floats(-20, 20), st.floats(-20, 20), st.floats(-3, 3), st.floats(0.1, 30), st.integers(2, 60))
def test_exact_on_uniform_and_uniformly_accelerated_motion(vx, vy, ay, reach, n):
    """A centred chord of a quadratic path is its tangent: exact in the clip, whatever the chord;
    at the ends the one-sided chord of uniform motion is exact too."""
    t = np.arange(n, dtype=np.float64)
    line = np.stack([3 + vx * t, -5 + vy * t], 1)
    np.testing.assert_allclose(chord_velocity(line, reach), np.tile([vx, vy], (n, 1)), atol=1e-9)
    arc = line + np.stack([np.zeros(n), 0.5 * ay * t * t], 1)
    vel = chord_velocity(arc, reach, most=4)
    inner = slice(4, n - 4)
    np.testing.assert_allclose(vel[inner], np.stack([np.full(n, vx), vy + ay * t], 1)[inner], atol=1e-9)


def test_chord_grows_only_as_far_as_it_must():
    t = np.arange(40, dtype=np.float64)
    fast = np.stack([5.0 * t, 0 * t], 1)
    slow = np.stack([0.5 * t, 0 * t], 1)
    noise = np.random.default_rng(0).normal(0, 0.3, (40, 2))
    # fast: the one-frame chord already reaches 8 px, so the jitter passes through
    v = chord_velocity(fast + noise, 8.0)
    np.testing.assert_allclose(v[1:-1], ((fast + noise)[2:] - (fast + noise)[:-2]) / 2)
    # slow: the chord spans 8 px (h = 8), and the jitter on the speed falls by 8
    v = chord_velocity(slow + noise, 8.0)
    assert np.abs(v[8:-8, 0] - 0.5).max() < 0.1 < np.abs((noise[2:, 0] - noise[:-2, 0]) / 2).max()
    # at rest: the longest chord, speed near zero
    assert np.hypot(*chord_velocity(noise, 8.0)[8:-8].T).max() < 0.1


def test_least_frames_and_short_input():
    p = np.stack([np.arange(10.0) * 10, np.zeros(10)], 1)
    v = chord_velocity(p, 1.0, least=3, most=3)
    np.testing.assert_allclose(v, np.tile([10.0, 0.0], (10, 1)))
    assert chord_velocity(np.zeros((1, 2)), 4.0).shape == (1, 2)
    assert chord_velocity(np.zeros((0, 2)), 4.0).shape == (0, 2)
    assert not chord_velocity(np.zeros((1, 2)), 4.0).any()
