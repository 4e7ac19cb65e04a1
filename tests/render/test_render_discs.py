"""Streak discs checked against the analytic disc: exact zeros, full interiors, total ink, blending."""

from __future__ import annotations

import numpy as np
import pytest

from mcflow.render.discs import DiscRenderer, render_discs

W, H = 64, 48


def pixel_distance(cx: float, cy: float, width: int = W, height: int = H) -> np.ndarray:
    """Distance from each pixel centre (column j at x = j, row i at y = i) to (cx, cy)."""
    ys, xs = np.mgrid[0:height, 0:width].astype(np.float64)
    return np.hypot(xs - cx, ys - cy)


def model_alpha(d: np.ndarray, r: float, a: float) -> np.ndarray:
    """The documented coverage model: a 1 px linear ramp centred on sqrt(r^2 - 1/12).

    Radii under 1.5 px are drawn at 1.5 px with alpha scaled by (r / 1.5)^2.
    """
    rr = max(r, 1.5)
    a_eff = a * min(1.0, r / rr) ** 2
    return 255.0 * a_eff * np.clip(np.sqrt(rr * rr - 1.0 / 12.0) + 0.5 - d, 0.0, 1.0)


@pytest.fixture
def renderer(ctx):
    with DiscRenderer(W, H, ctx=ctx) as r:
        yield r


def one(cx, cy, r, color):
    return (
        np.array([[cx, cy]], np.float32),
        np.array([r], np.float32),
        np.array([color], np.float32),
    )


@pytest.mark.parametrize("r", [1.5, 3.0, 6.5, 12.0, 20.0])
@pytest.mark.parametrize("color", [(1.0, 0.5, 0.25, 1.0), (0.2, 0.9, 0.6, 0.6), (1.0, 1.0, 1.0, 0.25)])
def test_disc_matches_analytic_disc(renderer, r, color):
    cx, cy = 30.0, 22.0  # a pixel centre
    img = renderer.render(*one(cx, cy, r, color)).astype(np.int32)
    d = pixel_distance(cx, cy)
    a = color[3]
    alpha = img[..., 3]
    assert (img[d > r + 1] == 0).all(), "ink beyond r + 1"
    interior = d < r - 1
    assert interior.any()
    assert np.abs(alpha[interior] - round(a * 255)).max() <= 1
    for ch in range(3):
        assert np.abs(img[..., ch][interior] - round(color[ch] * a * 255)).max() <= 1
    assert (img[..., :3] <= alpha[..., None]).all(), "not premultiplied"
    assert np.abs(alpha - model_alpha(d, r, a)).max() <= 1.0
    ink = alpha.sum() / 255.0
    assert ink == pytest.approx(np.pi * r * r * a, rel=0.02)


@pytest.mark.parametrize("cx, cy", [(20.25, 17.5), (33.7, 11.1), (9.5, 30.5)])
def test_subpixel_centres_keep_ink_and_shape(renderer, cx, cy):
    r, a = 5.0, 0.8
    img = renderer.render(*one(cx, cy, r, (0.0, 1.0, 0.0, a)))
    alpha = img[..., 3].astype(np.float64)
    d = pixel_distance(cx, cy)
    assert np.abs(alpha - model_alpha(d, r, a)).max() <= 1.0
    assert alpha.sum() / 255.0 == pytest.approx(np.pi * r * r * a, rel=0.02)
    ys, xs = np.mgrid[0:H, 0:W]
    assert (alpha * xs).sum() / alpha.sum() == pytest.approx(cx, abs=0.05)
    assert (alpha * ys).sum() / alpha.sum() == pytest.approx(cy, abs=0.05)


@pytest.mark.parametrize("r", [0.25, 0.5, 0.9, 1.4])
@pytest.mark.parametrize("cx, cy", [(30.0, 20.0), (30.5, 20.5), (30.3, 20.1)])
def test_small_radius_fades_but_keeps_ink(renderer, r, cx, cy):
    img = renderer.render(*one(cx, cy, r, (1.0, 1.0, 1.0, 1.0)))
    alpha = img[..., 3]
    d = pixel_distance(cx, cy)
    assert np.abs(alpha - model_alpha(d, r, 1.0)).max() <= 1.0
    # 8-bit rounding of a dozen faint pixels adds up to ~0.02 of ink.
    assert alpha.sum() / 255.0 == pytest.approx(np.pi * r * r, rel=0.02, abs=0.03)
    assert (d[alpha > 0] <= 2.5).all()


def test_overlap_is_premultiplied_over(renderer):
    c1, a1 = (1.0, 0.0, 0.0), 0.6
    c2, a2 = (0.0, 0.0, 1.0), 0.5
    centers = np.array([[24.0, 24.0], [36.0, 24.0]], np.float32)
    radii = np.array([10.0, 10.0], np.float32)
    colors = np.array([[*c1, a1], [*c2, a2]], np.float32)
    img = renderer.render(centers, radii, colors).astype(np.int32)
    d1, d2 = pixel_distance(24, 24), pixel_distance(36, 24)
    both = (d1 < 9) & (d2 < 9)
    assert both.sum() > 20
    # The framebuffer holds 8 bits: the first disc is rounded before the second is blended on.
    dst = np.round(np.array([*c1, 1.0]) * a1 * 255)
    src = np.array([*c2, 1.0]) * a2 * 255
    expect = np.round(src + dst * (1.0 - a2))
    assert expect[3] == round(255 * (a1 + a2 * (1 - a1)))
    assert np.abs(img[both] - expect).max() <= 1
    only1 = (d1 < 9) & (d2 > 11)
    assert np.abs(img[only1] - np.round(np.array([*c1, 1.0]) * a1 * 255)).max() <= 1
    # Array order is draw order: reversed, red ends on top and the overlap's colour changes.
    rev = renderer.render(centers[::-1].copy(), radii[::-1].copy(), colors[::-1].copy()).astype(np.int32)
    assert (rev[both][:, 0] > img[both][:, 0] + 50).all()
    assert (rev[both][:, 2] < img[both][:, 2] - 50).all()


def test_y_axis_points_down_and_x_right(renderer):
    centers = np.array([[10.0, 2.0], [50.0, 40.0]], np.float32)
    colors = np.array([[1.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0]], np.float32)
    img = renderer.render(centers, np.array([1.5, 1.5], np.float32), colors)
    red, green = img[..., 0], img[..., 1]
    assert np.unravel_index(np.argmax(red), red.shape) == (2, 10)  # row 2 from the top, column 10
    assert np.unravel_index(np.argmax(green), green.shape) == (40, 50)
    assert red[2, 10] == 255 and red[H - 3, 10] == 0 and red[2, W - 11] == 0


def test_zero_discs_give_a_transparent_layer(renderer):
    renderer.render(*one(30.0, 20.0, 8.0, (1.0, 1.0, 1.0, 1.0)))
    empty = np.zeros((0, 2), np.float32), np.zeros(0, np.float32), np.zeros((0, 4), np.float32)
    img = renderer.render(*empty)
    assert img.shape == (H, W, 4) and img.dtype == np.uint8
    assert not img.any()


def test_invisible_discs_draw_nothing(renderer):
    centers = np.array([[30.0, 20.0], [10.0, 10.0], [40.0, 30.0]], np.float32)
    radii = np.array([0.0, -3.0, 6.0], np.float32)
    colors = np.array([[1, 1, 1, 1], [1, 1, 1, 1], [1, 1, 1, 0]], np.float32)
    assert not renderer.render(centers, radii, colors).any()


@pytest.mark.parametrize("cx, cy", [(-3.0, 5.0), (W + 2.0, H + 2.0), (W / 2, -6.5), (-40.0, -40.0)])
def test_discs_partly_outside_are_clipped(renderer, cx, cy):
    r, a = 8.0, 0.9
    img = renderer.render(*one(cx, cy, r, (1.0, 1.0, 0.0, a)))
    assert np.abs(img[..., 3] - model_alpha(pixel_distance(cx, cy), r, a)).max() <= 1.0


def test_clear_false_draws_on_top_of_the_previous_call(renderer):
    rng = np.random.default_rng(7)
    centers = rng.uniform([0, 0], [W, H], size=(40, 2)).astype(np.float32)
    radii = rng.uniform(1, 8, size=40).astype(np.float32)
    colors = rng.uniform(0, 1, size=(40, 4)).astype(np.float32)
    at_once = renderer.render(centers, radii, colors).copy()
    renderer.render(centers[:15], radii[:15], colors[:15])
    split = renderer.render(centers[15:], radii[15:], colors[15:], clear=False)
    assert np.array_equal(at_once, split)
    assert (at_once[..., :3] <= at_once[..., 3:]).all()


def test_multisampled_matches_single_sampled(ctx):
    rng = np.random.default_rng(3)
    args = (
        rng.uniform([0, 0], [W, H], size=(30, 2)).astype(np.float32),
        rng.uniform(0.5, 9, size=30).astype(np.float32),
        rng.uniform(0, 1, size=(30, 4)).astype(np.float32),
    )
    with DiscRenderer(W, H, ctx=ctx) as plain, DiscRenderer(W, H, samples=4, ctx=ctx) as msaa:
        a, b = plain.render(*args), msaa.render(*args)
    assert a.any()
    assert np.abs(a.astype(np.int32) - b).max() <= 1


def test_instance_buffer_grows_and_out_buffer_is_used(renderer):
    rng = np.random.default_rng(11)
    small = (
        rng.uniform([0, 0], [W, H], size=(5, 2)).astype(np.float32),
        rng.uniform(1, 6, size=5).astype(np.float32),
        rng.uniform(0, 1, size=(5, 4)).astype(np.float32),
    )
    first = renderer.render(*small).copy()
    big = (
        rng.uniform([0, 0], [W, H], size=(3000, 2)).astype(np.float32),
        np.full(3000, 2.0, np.float32),
        np.tile(np.float32([0.1, 0.2, 0.3, 0.05]), (3000, 1)),
    )
    assert renderer.render(*big)[..., 3].max() > 100
    out = np.full((H, W, 4), 77, np.uint8)
    again = renderer.render(*small, out=out)
    assert again is out
    assert np.array_equal(again, first)
    with pytest.raises(ValueError, match="out must be"):
        renderer.render(*small, out=np.zeros((H, W, 3), np.uint8))


def test_one_colour_broadcasts_and_one_shot_helper(ctx):
    centers = np.array([[5.0, 5.0], [20.0, 9.0]], np.float32)
    radii = np.array([3.0, 4.0], np.float32)
    img = render_discs(centers, radii, np.float32([0.0, 0.0, 1.0, 1.0]), 32, 16)
    assert img.shape == (16, 32, 4)
    assert img[5, 5].tolist() == [0, 0, 255, 255] and img[9, 20].tolist() == [0, 0, 255, 255]


def test_release_and_recreate(ctx):
    r = DiscRenderer(16, 16, ctx=ctx)
    r.render(*one(8.0, 8.0, 3.0, (1, 1, 1, 1)))
    r.release()
    r.release()
    with pytest.raises(RuntimeError, match="after release"):
        r.render(*one(8.0, 8.0, 3.0, (1, 1, 1, 1)))
    # A released framebuffer must not stay bound: making a multisampled one next used to fail.
    with DiscRenderer(16, 16, samples=4, ctx=ctx) as again:
        assert again.render(*one(8.0, 8.0, 3.0, (1, 1, 1, 1)))[8, 8, 3] == 255


@pytest.mark.parametrize(
    "centers, radii, colors, match",
    [
        (np.zeros((3,), np.float32), np.zeros(3, np.float32), np.zeros((3, 4), np.float32), "centers"),
        (np.zeros((3, 2), np.float32), np.zeros(2, np.float32), np.zeros((3, 4), np.float32), "radii"),
        (np.zeros((3, 2), np.float32), np.zeros(3, np.float32), np.zeros((3, 3), np.float32), "colors"),
        (np.full((1, 2), np.nan, np.float32), np.ones(1, np.float32), np.ones((1, 4), np.float32), "finite"),
    ],
)
def test_bad_inputs_are_rejected(renderer, centers, radii, colors, match):
    with pytest.raises(ValueError, match=match):
        renderer.render(centers, radii, colors)


def test_bad_sizes_are_rejected(ctx):
    with pytest.raises(ValueError, match="positive"):
        DiscRenderer(0, 10, ctx=ctx)
    with pytest.raises(ValueError, match="samples"):
        DiscRenderer(8, 8, samples=ctx.max_samples + 1, ctx=ctx)
