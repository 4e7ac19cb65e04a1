"""Ghost lines and the cue layer, checked against the analytic stroke: ink, joints, interpolation, order."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from mcflow.render.discs import DiscRenderer
from mcflow.render.layer import CueLayer, render_lines
from mcflow.render.lines import MERGE_DISTANCE, line_segments
from mcflow.render.programs import program_files

W, H = 64, 48


def stroke_field(points, widths, closed: bool = False, width: int = W, height: int = H):
    """The documented stroke model at every pixel centre: the largest w(s)/2 - dist over segments.

    Returns that field and the projection parameter and segment index of the segment
    giving it (widths below 1 px count as 1 px, as drawn).
    """
    pts = np.asarray(points, np.float64)
    wid = np.broadcast_to(np.asarray(widths, np.float64), (len(pts),))
    ys, xs = np.mgrid[0:height, 0:width].astype(np.float64)
    pix = np.stack([xs, ys], axis=-1)
    pairs = [(i, i + 1) for i in range(len(pts) - 1)] or [(0, 0)]
    if closed:
        pairs.append((len(pts) - 1, 0))
    best = np.full((height, width), -np.inf)
    best_s = np.zeros((height, width))
    best_k = np.zeros((height, width), int)
    for k, (i, j) in enumerate(pairs):
        ab = pts[j] - pts[i]
        d = pix - pts[i]
        len2 = ab @ ab
        s = np.clip(d @ ab / len2, 0.0, 1.0) if len2 > 0 else np.zeros((height, width))
        dist = np.linalg.norm(d - s[..., None] * ab, axis=-1)
        f = 0.5 * np.maximum(wid[i] + s * (wid[j] - wid[i]), 1.0) - dist
        better = f > best
        best = np.where(better, f, best)
        best_s = np.where(better, s, best_s)
        best_k = np.where(better, k, best_k)
    return best, best_s, best_k


def model_alpha(points, widths, alpha: float, closed: bool = False) -> np.ndarray:
    """Alpha levels (0..255) of a one-colour stroke of width >= 1 px: clamp(field + 0.5, 0, 1) * alpha."""
    field, _, _ = stroke_field(points, widths, closed)
    return 255.0 * alpha * np.clip(field + 0.5, 0.0, 1.0)


def offset_area(points, r: float, closed: bool = False) -> float:
    """Exact area of the set within r of a polyline (round joins and caps, no overlap beyond joints)."""
    pts = np.asarray(points, np.float64)
    ring = np.vstack([pts, pts[:1]]) if closed else pts
    steps = np.diff(ring, axis=0)
    area = 2.0 * r * np.linalg.norm(steps, axis=1).sum() + (0.0 if closed else np.pi * r * r)
    dirs = steps / np.linalg.norm(steps, axis=1, keepdims=True)
    pairs = zip(dirs, np.vstack([dirs[1:], dirs[:1]])) if closed else itertools.pairwise(dirs)
    for u, v in pairs:
        turn = np.arccos(np.clip(u @ v, -1.0, 1.0))
        area -= r * r * (np.tan(turn / 2) - turn / 2)  # inner overlap counted twice, outer wedge missing
    return area


def one(points, color, widths, closed=None):
    points = np.asarray(points, np.float32)
    return points, np.asarray(color, np.float32), np.asarray(widths, np.float32), [0, len(points)], closed


@pytest.fixture
def layer(ctx):
    with CueLayer(W, H, ctx=ctx) as cue:
        yield cue


def draw(layer, *args) -> np.ndarray:
    layer.clear()
    layer.lines(*args)
    return layer.read().astype(np.int32)


def test_opaque_horizontal_line_has_full_interior_and_exact_ink(layer):
    w, length = 4.0, 40.0
    img = draw(layer, *one([[10, 20], [50, 20]], (1.0, 0.5, 0.25, 1.0), w))
    assert (img[18:23, 10:51, 3] >= 127).all()
    assert (img[19:22, 10:51] == [255, 128, 64, 255]).all()
    assert img[19:22, 10:51, 3].min() == 255 and img[17, 30, 3] == 0 and img[23, 30, 3] == 0
    assert np.abs(img[..., 3] - model_alpha([[10, 20], [50, 20]], w, 1.0)).max() <= 1
    ink = img[..., 3].sum() / 255.0
    assert ink == pytest.approx(length * w + np.pi * w * w / 4, rel=0.02)
    assert (img[..., :3] <= img[..., 3:]).all(), "not premultiplied"


@pytest.mark.parametrize(
    "points, w",
    [
        ([[10, 10], [40, 10], [40, 40]], 6.0),  # L
        ([[5, 10], [15, 35], [25, 10.5], [35, 35.3], [45, 10], [58, 36]], 5.0),  # zig-zag
        ([[5.3, 20.2], [55.1, 22.6], [8.4, 27.0]], 5.0),  # 170 degree turn
        ([[5, 20], [55, 20], [5, 20.5]], 4.0),  # nearly folded back
        ([[6, 40], [20.5, 8.25], [33, 30], [47.75, 12.5], [58, 41]], 2.5),  # sub-pixel vertices
    ],
)
def test_translucent_polyline_is_blended_once_with_no_gaps(layer, points, w):
    img = draw(layer, *one(points, (0.2, 1.0, 0.4, 0.25), w))
    alpha = img[..., 3]
    assert alpha.max() <= 0.25 * 255 + 1, "double blending at a joint"
    assert np.abs(alpha - model_alpha(points, w, 0.25)).max() <= 1
    field, _, _ = stroke_field(points, w)
    assert (alpha[field > 0.5] == 64).all(), "gap inside the stroke"


@pytest.mark.parametrize(
    "points, w",
    [
        ([[10, 10], [40, 10], [40, 40]], 6.0),
        ([[5, 10], [15, 35], [25, 10.5], [35, 35.3], [45, 10], [58, 36]], 5.0),
    ],
)
def test_bent_polyline_ink_matches_analytic_area(layer, points, w):
    img = draw(layer, *one(points, (1.0, 1.0, 1.0, 0.25), w))
    assert img[..., 3].sum() / 255.0 == pytest.approx(0.25 * offset_area(points, w / 2), rel=0.03)


def test_closed_square_covers_uniformly(layer):
    square = [[10, 8], [52, 8], [52, 40], [10, 40]]
    w = 5.0
    img = draw(layer, *one(square, (1.0, 0.0, 0.0, 0.25), w, np.array([True])))
    alpha = img[..., 3]
    field, _, _ = stroke_field(square, w, closed=True)
    assert alpha.max() == 64 and (alpha[field > 0.5] == 64).all()
    assert np.abs(alpha - model_alpha(square, w, 0.25, closed=True)).max() <= 1
    assert alpha.sum() / 255.0 == pytest.approx(0.25 * offset_area(square, w / 2, closed=True), rel=0.02)
    # Open, the first corner is a pair of round caps instead of a join.
    open_img = draw(layer, *one(square, (1.0, 0.0, 0.0, 0.25), w))
    assert open_img[8, 30, 3] == 64 and open_img[24, 10, 3] == 0
    # A repeated first vertex is the same ring.
    repeated = draw(layer, *one([*square, square[0]], (1.0, 0.0, 0.0, 0.25), w, np.array([True])))
    assert np.array_equal(repeated, img)


def test_per_vertex_alpha_interpolates_along_the_line(layer):
    colors = np.float32([[1.0, 1.0, 1.0, 0.0], [1.0, 1.0, 1.0, 1.0]])
    img = draw(layer, np.float32([[8, 24], [56, 24]]), colors, np.float32([6, 6]), [0, 2])
    for x in (8, 14, 20, 29, 32, 41, 50, 56):
        assert abs(img[24, x, 3] - 255 * (x - 8) / 48) <= 2, x
    assert (img[24, 8:57, 3][1:] >= img[24, 8:57, 3][:-1]).all()


def test_colour_interpolates_premultiplied(layer):
    colors = np.float32([[1.0, 0.0, 0.0, 1.0], [0.0, 0.0, 1.0, 0.5]])
    img = draw(layer, np.float32([[8, 24], [56, 24]]), colors, np.float32([6, 6]), [0, 2])
    for x in (8, 20, 32, 44, 56):
        s = (x - 8) / 48
        expect = (1 - s) * np.float64([255, 0, 0, 255]) + s * np.float64([0, 0, 127.5, 127.5])
        assert np.abs(img[24, x] - expect).max() <= 2, x


def test_width_interpolates_along_the_line(layer):
    w0, w1 = 2.0, 12.0
    img = draw(layer, np.float32([[8, 24], [56, 24]]), np.float32([1, 1, 1, 1]), np.float32([w0, w1]), [0, 2])
    for x in (12, 20, 32, 44, 50):
        w = w0 + (w1 - w0) * (x - 8) / 48
        # A 1 px linear ramp sampled at pixel centres sums to the stroke's exact width.
        assert img[:, x, 3].sum() / 255.0 == pytest.approx(w, rel=0.02), x
    assert np.abs(img[..., 3] - model_alpha([[8, 24], [56, 24]], [w0, w1], 1.0)).max() <= 1


@pytest.mark.parametrize("w", [0.25, 0.5, 0.8])
def test_thin_lines_fade_but_keep_ink(layer, w):
    points = [[8.3, 12.6], [55.2, 35.1]]
    thin = draw(layer, *one(points, (1.0, 1.0, 1.0, 1.0), w))[..., 3]
    ref = draw(layer, *one(points, (1.0, 1.0, 1.0, 1.0), 1.0))[..., 3]
    # Drawn 1 px wide with alpha w: the same pixels, ink in proportion to the width.
    assert ((thin > 0) <= (ref > 0)).all()
    assert thin.sum() / ref.sum() == pytest.approx(w, rel=0.02)
    assert np.abs(thin - w * ref).max() <= 1


def test_one_vertex_is_a_dot_and_empty_polylines_draw_nothing(layer):
    points = np.float32([[20, 20], [44.5, 30.5]])
    colors = np.float32([1, 1, 1, 1])
    img = draw(layer, points, colors, np.float32([7, 4]), [0, 0, 1, 1, 2, 2])
    assert img[..., 3].sum() / 255.0 == pytest.approx(np.pi * (3.5**2 + 2**2), rel=0.02)
    ys, xs = np.mgrid[0:H, 0:W]
    d1, d2 = np.hypot(xs - 20, ys - 20), np.hypot(xs - 44.5, ys - 30.5)
    assert (img[d1 < 2.9, 3] == 255).all() and (img[d2 < 1.4, 3] == 255).all()
    assert (img[(d1 > 4.1) & (d2 > 2.6)] == 0).all()


def test_repeated_vertices_are_merged(layer):
    points = np.float32([[10, 10], [10, 10], [40, 30], [40, 30 + MERGE_DISTANCE / 4], [20, 40]])
    merged = np.float32([[10, 10], [40, 30], [20, 40]])
    a = draw(layer, *one(points, (1, 1, 1, 0.25), 4.0))
    b = draw(layer, *one(merged, (1, 1, 1, 0.25), 4.0))
    assert np.array_equal(a, b) and a[..., 3].max() == 64
    assert line_segments(*one(points, (1, 1, 1, 1), 4.0)).shape == (2, 20)
    # A polyline of one point repeated is a dot.
    dot = draw(layer, *one([[30, 20]] * 3, (1, 1, 1, 0.5), 7.0))
    assert dot[..., 3].sum() / 255.0 == pytest.approx(0.5 * np.pi * 3.5**2, rel=0.02)


def test_separate_polylines_blend_over_each_other(layer):
    points = np.float32([[8, 24], [56, 24], [32, 4], [32, 44]])
    img = draw(layer, points, np.float32([1, 1, 1, 0.25]), np.float32(6), [0, 2, 4])
    assert img[24, 32, 3] == round(255 * (0.25 + 0.25 * 0.75))
    assert img[24, 12, 3] == 64 and img[8, 32, 3] == 64


def test_random_monotone_polylines_match_the_model(layer):
    rng = np.random.default_rng(5)
    for _ in range(4):
        xs = np.cumsum(rng.uniform(9, 14, size=5)) - 4
        points = np.stack([xs, rng.uniform(6, H - 6, size=5)], axis=1).astype(np.float32)
        widths = rng.uniform(1.0, 5.0, size=5).astype(np.float32)
        img = draw(layer, points, np.float32([0.3, 0.6, 0.9, 0.4]), widths, [0, 5])
        assert np.abs(img[..., 3] - model_alpha(points, widths, 0.4)).max() <= 1


def test_discs_and_lines_blend_in_call_order(ctx):
    line = (np.float32([[4, 24], [60, 24]]), np.float32([0, 0, 1, 1]), np.float32(6), [0, 2])
    disc = (np.float32([[32, 24]]), np.float32([8]), np.float32([[1, 0, 0, 1]]))
    with CueLayer(W, H, ctx=ctx) as cue:
        cue.lines(*line)
        cue.discs(*disc)
        disc_on_top = cue.read().copy()
        cue.clear()
        cue.discs(*disc)
        cue.lines(*line)
        line_on_top = cue.read()
    assert disc_on_top[24, 32].tolist() == [255, 0, 0, 255]
    assert line_on_top[24, 32].tolist() == [0, 0, 255, 255]
    assert disc_on_top[24, 8].tolist() == line_on_top[24, 8].tolist() == [0, 0, 255, 255]
    assert line_on_top[18, 32].tolist() == [255, 0, 0, 255]  # disc outside the line's width


def test_cue_layer_discs_match_disc_renderer(ctx):
    rng = np.random.default_rng(2)
    args = (
        rng.uniform([0, 0], [W, H], size=(25, 2)).astype(np.float32),
        rng.uniform(0.5, 9, size=25).astype(np.float32),
        rng.uniform(0, 1, size=(25, 4)).astype(np.float32),
    )
    with CueLayer(W, H, ctx=ctx) as cue, DiscRenderer(W, H, ctx=ctx) as discs:
        cue.discs(*args)
        assert np.array_equal(cue.read(), discs.render(*args))


def test_multisampled_layer_matches_single_sampled(ctx):
    args = one([[5, 10], [15, 35], [25, 10.5], [35, 35.3]], (0.5, 0.2, 0.9, 0.5), 4.5)
    with CueLayer(W, H, ctx=ctx) as plain, CueLayer(W, H, samples=4, ctx=ctx) as msaa:
        plain.lines(*args)
        msaa.lines(*args)
        a, b = plain.read(), msaa.read()
    assert a.any() and np.abs(a.astype(np.int32) - b).max() <= 1


def test_empty_input_gives_a_transparent_layer(layer):
    layer.lines(*one([[10, 10], [50, 40]], (1, 1, 1, 1), 5.0))
    layer.clear()
    layer.lines(np.zeros((0, 2), np.float32), np.zeros((0, 4), np.float32), np.zeros(0, np.float32), [0])
    layer.lines(np.zeros((0, 2), np.float32), np.zeros((0, 4), np.float32), np.zeros(0, np.float32), [0, 0, 0])
    img = layer.read()
    assert img.shape == (H, W, 4) and img.dtype == np.uint8 and not img.any()
    invisible = (np.float32([[10, 10], [50, 40], [5, 5]]), np.float32([[1, 1, 1, 0], [1, 1, 1, 0], [1, 1, 1, 1]]))
    layer.lines(*invisible, np.float32([4, 4, 0]), [0, 2, 3])
    assert not layer.read().any()


def test_readback_into_out_and_buffer_growth(layer):
    small = one([[10, 10], [50, 40]], (0.3, 0.6, 0.9, 0.7), 3.0)
    first = draw(layer, *small)
    rng = np.random.default_rng(9)
    many = rng.uniform([0, 0], [W, H], size=(3000, 2)).astype(np.float32)
    layer.lines(many, np.float32([1, 1, 1, 0.05]), np.float32(1.5), np.arange(0, 3001, 10))
    assert layer.read()[..., 3].max() > 100
    layer.clear()
    layer.lines(*small)
    out = np.full((H, W, 4), 77, np.uint8)
    assert layer.read(out=out) is out
    assert np.array_equal(out, first)
    with pytest.raises(ValueError, match="out must be"):
        layer.read(out=np.zeros((H, W, 4), np.float32))


def test_one_shot_helper_and_release(ctx):
    img = render_lines(np.float32([[2, 4], [28, 4]]), np.float32([0, 1, 0, 1]), np.float32(3), [0, 2], 32, 16)
    assert img.shape == (16, 32, 4) and img[4, 15].tolist() == [0, 255, 0, 255] and img[8, 15, 3] == 0
    cue = CueLayer(16, 16, ctx=ctx)
    cue.release()
    cue.release()
    for call in (cue.clear, cue.read, lambda: cue.lines(*one([[1, 1], [9, 9]], (1, 1, 1, 1), 2.0))):
        with pytest.raises(RuntimeError, match="after release"):
            call()
    with pytest.raises(ValueError, match="positive"):
        CueLayer(0, 8, ctx=ctx)


P2 = np.zeros((3, 2), np.float32)
C4 = np.ones((3, 4), np.float32)
W3 = np.ones(3, np.float32)


@pytest.mark.parametrize(
    "args, match",
    [
        ((np.zeros(3, np.float32), C4, W3, [0, 3]), r"points must have shape \(N, 2\)"),
        ((P2, np.ones((3, 3), np.float32), W3, [0, 3]), r"colors must have shape \(3, 4\)"),
        ((P2, C4, np.ones(2, np.float32), [0, 3]), r"widths must have shape \(3,\)"),
        ((P2, C4, W3, [0, 2]), "offsets must be non-decreasing from 0 to len"),
        ((P2, C4, W3, [0, 2, 1, 3]), "offsets must be non-decreasing"),
        ((P2, C4, W3, [1, 3]), "offsets must be non-decreasing"),
        ((P2, C4, W3, [0.0, 3.0]), "offsets must be integers"),
        ((P2, C4, W3, np.zeros((2, 2), int)), r"offsets must have shape \(P \+ 1,\)"),
        ((P2, C4, W3, [0, 3], np.array([True, False])), r"closed must be a bool array of shape \(1,\)"),
        ((P2, C4, W3, [0, 3], np.array([1])), "closed must be a bool array"),
        ((np.float32([[0, 0], [np.nan, 1], [2, 2]]), C4, W3, [0, 3]), "finite"),
        ((P2, C4, np.float32([1, np.inf, 1]), [0, 3]), "finite"),
    ],
)
def test_bad_inputs_are_rejected(layer, args, match):
    with pytest.raises(ValueError, match=match):
        layer.lines(*args)


def test_line_program_files_are_the_shader_and_its_include():
    assert [p.name for p in program_files("line")] == ["line.glsl", "coords.glsl"]
