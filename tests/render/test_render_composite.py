"""Premultiplied compositing: exact integer results on known inputs, and the real-valued formula."""

from __future__ import annotations

import numpy as np
import pytest

from mcflow.render.composite import over, over_layers, premultiply


def px(*values) -> np.ndarray:
    return np.array([[values]], np.uint8)


def test_over_known_values():
    frame = px(200, 100, 0)
    assert over(px(0, 0, 0, 0), frame).tolist() == [[[200, 100, 0]]]
    assert over(px(10, 20, 30, 255), frame).tolist() == [[[10, 20, 30]]]
    # 64 + round(200 * 127 / 255) = 64 + round(99.61); round(100 * 127 / 255) = round(49.80)
    assert over(px(64, 0, 0, 128), frame).tolist() == [[[164, 50, 0]]]
    # opacity 0.5 -> w = 128: round((64 * 128 * 255 + 200 * (65025 - 128 * 128)) / 65025) = round(181.73),
    # round(100 * (65025 - 16384) / 65025) = round(74.80)
    assert over(px(64, 0, 0, 128), frame, opacity=0.5).tolist() == [[[182, 75, 0]]]
    # w = round(0.31 * 255) = 79: round((250 * 79 * 255 + 10 * (65025 - 250 * 79)) / 65025) = round(84.42),
    # round(10 * (65025 - 250 * 79) / 65025) = round(6.96)
    assert over(px(250, 0, 0, 250), px(10, 10, 10), opacity=0.31).tolist() == [[[84, 7, 7]]]
    assert over(px(64, 0, 0, 128), frame, opacity=0.0).tolist() == [[[200, 100, 0]]]
    # invalid premultiplied input (colour above alpha) saturates instead of wrapping
    assert over(px(255, 0, 0, 10), px(255, 0, 0)).tolist() == [[[255, 0, 0]]]


@pytest.mark.parametrize("opacity", [1.0, 0.37, 0.999])
def test_over_is_the_real_formula_within_one_level(opacity):
    rng = np.random.default_rng(5)
    alpha = rng.integers(0, 256, size=(64, 48, 1))
    color = (rng.uniform(size=(64, 48, 3)) * alpha).round()
    layer = np.concatenate([color, alpha], axis=2).astype(np.uint8)
    frame = rng.integers(0, 256, size=(64, 48, 3)).astype(np.uint8)
    got = over(layer, frame, opacity)
    expect = layer[..., :3] * opacity + frame * (1.0 - layer[..., 3:] * opacity / 255.0)
    assert got.dtype == np.uint8 and got.shape == frame.shape
    assert np.abs(got - expect).max() <= 1.0
    w = np.floor(opacity * 255 + 0.5) / 255  # the quantised opacity: then it is one exact rounding
    quantised = layer[..., :3] * w + frame * (1.0 - layer[..., 3:] * w / 255.0)
    assert np.array_equal(got, np.floor(quantised + 0.5))
    assert frame.flags.writeable and not np.shares_memory(got, frame)


def test_over_layers_known_values_and_identities():
    bottom = px(0, 100, 0, 200)
    top = px(50, 0, 0, 100)
    # top + round(bottom * 155 / 255): 0 + round(60.78) = 61, round(121.57) = 122
    assert over_layers(bottom, top).tolist() == [[[50, 61, 0, 222]]]
    assert over_layers(bottom, px(0, 0, 0, 0)).tolist() == bottom.tolist()
    assert over_layers(px(0, 0, 0, 0), top).tolist() == top.tolist()
    assert over_layers(bottom, px(1, 2, 3, 255)).tolist() == [[[1, 2, 3, 255]]]
    assert over_layers(bottom, top, opacity=0.0).tolist() == bottom.tolist()


def test_flattening_layers_then_compositing_matches_compositing_in_turn():
    rng = np.random.default_rng(9)

    def layer():
        a = rng.integers(0, 256, size=(32, 32, 1))
        return np.concatenate([(rng.uniform(size=(32, 32, 3)) * a).round(), a], axis=2).astype(np.uint8)

    bottom, top = layer(), layer()
    frame = rng.integers(0, 256, size=(32, 32, 3)).astype(np.uint8)
    flat = over(over_layers(bottom, top), frame).astype(np.int32)
    in_turn = over(top, over(bottom, frame)).astype(np.int32)
    assert np.abs(flat - in_turn).max() <= 2
    merged = over_layers(bottom, top)
    assert (merged[..., :3] <= merged[..., 3:]).all()


def test_premultiply_known_values():
    assert premultiply(px(255, 128, 0, 128)).tolist() == [[[128, 64, 0, 128]]]
    assert premultiply(px(200, 10, 99, 0)).tolist() == [[[0, 0, 0, 0]]]
    assert premultiply(px(200, 10, 99, 255)).tolist() == [[[200, 10, 99, 255]]]


def test_premultiply_rounds_every_colour_and_alpha_to_nearest():
    v = np.arange(256)
    rgba = np.zeros((256, 256, 4), np.uint8)
    rgba[..., :3] = v[:, None, None]
    rgba[..., 3] = v[None, :]
    exact = np.floor(v[:, None] * v[None, :] / 255.0 + 0.5).astype(np.uint8)   # never a tie: 255 is odd
    out = premultiply(rgba)
    assert all(np.array_equal(out[..., c], exact) for c in range(3)) and np.array_equal(out[..., 3], rgba[..., 3])


def test_composite_rejects_bad_inputs():
    with pytest.raises(ValueError, match="layer must be"):
        over(np.zeros((4, 4, 3), np.uint8), np.zeros((4, 4, 3), np.uint8))
    with pytest.raises(ValueError, match="frame must be"):
        over(np.zeros((4, 4, 4), np.uint8), np.zeros((4, 4, 3), np.float32))
    with pytest.raises(ValueError, match="4x4 but frame is 5x4"):
        over(np.zeros((4, 4, 4), np.uint8), np.zeros((4, 5, 3), np.uint8))
    with pytest.raises(ValueError, match="opacity"):
        over(np.zeros((4, 4, 4), np.uint8), np.zeros((4, 4, 3), np.uint8), opacity=1.5)
    with pytest.raises(ValueError, match="shapes differ"):
        over_layers(np.zeros((4, 4, 4), np.uint8), np.zeros((4, 5, 4), np.uint8))


def test_disc_layer_over_frame(ctx):
    from mcflow.render.discs import render_discs

    layer = render_discs(np.float32([[8.0, 8.0]]), np.float32([4.0]), np.float32([0.0, 0.0, 1.0, 0.5]), 16, 16)
    frame = np.full((16, 16, 3), 200, np.uint8)
    out = over(layer, frame)
    assert out[8, 8].tolist() == [100, 100, 228]  # 0 + round(200 * 127 / 255), 128 + 100
    assert out[0, 0].tolist() == [200, 200, 200]


@pytest.mark.parametrize("opacity", [1.0, 0.4])
def test_sparse_layers_composite_exactly_as_the_full_formula(opacity):
    """Compositing is computed only in the box of the layer's non-zero pixels; the result is the
    full-frame formula's, bit for bit (also for colour without alpha and for an empty layer)."""
    from mcflow.render.composite import _over, _weight, over, over_layers

    rng = np.random.default_rng(3)
    frame = rng.integers(0, 256, (60, 80, 3), dtype=np.uint8)
    layer = np.zeros((60, 80, 4), np.uint8)
    layer[10:20, 30:50] = rng.integers(0, 256, (10, 20, 4), dtype=np.uint8)
    layer[45, 5] = (40, 0, 0, 0)   # colour with no alpha (additive): must still be added
    w = _weight(opacity)
    assert np.array_equal(over(layer, frame, opacity), _over(layer, frame, w))
    bottom = rng.integers(0, 256, (60, 80, 4), dtype=np.uint8)
    assert np.array_equal(over_layers(bottom, layer, opacity), _over(layer, bottom, w))
    empty = np.zeros_like(layer)
    assert np.array_equal(over(empty, frame, opacity), frame)
    big = np.zeros((70, 90, 4), np.uint8)   # a layer that is a view into a larger one (not contiguous)
    big[5:65, 7:87] = layer
    assert not big[5:65, 7:87].flags.c_contiguous
    assert np.array_equal(over(big[5:65, 7:87], frame, opacity), _over(layer, frame, w))
    assert np.array_equal(over(layer[:, :1], frame[:, :1], opacity), _over(layer[:, :1], frame[:, :1], w))
