"""User outlines: loading (JSON, mask PNG, inline), every validation error, resampling, shrink-wrap."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from mcflow.synth import make_scene
from mcflow.vision.outlines import OutlineError, Outlines, load_outlines
from mcflow.vision.polygons import first_crossing, polygon_area, polygon_mask, resample_closed, shrink_wrap

DATA = Path(__file__).resolve().parents[2].parent / "shared" / "data"
SOCCER = DATA / "davis_soccerball"

TRI = [[10, 10], [50, 12], [30, 40]]
SQUARE = [[20, 20], [60, 20], [60, 60], [20, 60]]


def iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / (a | b).sum())


def write_json(tmp_path, data, name="outlines.json") -> Path:
    p = tmp_path / name
    p.write_text(json.dumps(data))
    return p


def label_image(w=160, h=120) -> np.ndarray:
    lab = np.zeros((h, w), np.uint8)
    cv2.circle(lab, (50, 60), 30, 1, -1)
    cv2.rectangle(lab, (100, 20), (140, 90), 2, -1)
    return lab


# ---------------------------------------------------------------------- loading
def test_json_file_loads_in_order_as_float32(tmp_path):
    p = write_json(tmp_path, {"frame": 7, "features": {"ball": SQUARE, "bat": TRI}})
    out = load_outlines(p, image_size=(100, 80))
    assert isinstance(out, Outlines) and out.frame == 7
    assert list(out.features) == ["ball", "bat"]
    assert out.features["ball"].dtype == np.float32 and out.features["ball"].shape == (4, 2)
    np.testing.assert_array_equal(out.features["bat"], np.array(TRI, np.float32))
    assert not out.features["ball"].flags.writeable


def test_json_names_select_and_reorder_and_frame_defaults(tmp_path):
    p = write_json(tmp_path, {"features": {"ball": SQUARE, "bat": TRI}})
    out = load_outlines(str(p), names=["bat"], frame=3)
    assert list(out.features) == ["bat"] and out.frame == 3
    assert load_outlines(p).frame == 0


def test_inline_dict_matches_json(tmp_path):
    data = {"frame": 2, "features": {"ball": SQUARE}}
    a, b = load_outlines(data), load_outlines(write_json(tmp_path, data))
    assert a.frame == b.frame == 2
    np.testing.assert_array_equal(a.features["ball"], b.features["ball"])


def test_closing_and_repeated_points_are_dropped():
    out = load_outlines({"features": {"ball": [[20, 20], [60, 20], [60, 20], [60, 60], [20, 60], [20, 20]]}})
    assert out.features["ball"].shape == (4, 2)


def test_mask_png_gives_simplified_contours(tmp_path):
    lab = label_image()
    p = tmp_path / "mask.png"
    cv2.imwrite(str(p), lab)
    out = load_outlines(p, names=["ball", "box"], frame=5, image_size=(160, 120))
    assert out.frame == 5 and list(out.features) == ["ball", "box"]
    disc = out.features["ball"]
    assert 24 <= len(disc) <= 64  # the raw contour of a radius-30 disc has ~170 pixels
    assert iou(polygon_mask(disc, (160, 120)), lab == 1) > 0.97
    assert iou(polygon_mask(out.features["box"], (160, 120)), lab == 2) > 0.97
    assert first_crossing(disc) is None
    default = load_outlines(p)
    assert list(default.features) == ["feature1", "feature2"] and default.frame == 0


def test_mask_ids_may_skip_a_value_without_names(tmp_path):
    lab = label_image()
    lab[lab == 2] = 3
    p = tmp_path / "mask.png"
    cv2.imwrite(str(p), lab)
    assert list(load_outlines(p).features) == ["feature1", "feature3"]


def test_polygon_mask_and_area():
    m = polygon_mask(np.array(SQUARE, np.float32), (100, 80))
    assert m.shape == (80, 100) and m.dtype == bool
    assert m.sum() == 41 * 41  # pixel centres 20..60 inclusive
    assert polygon_area(SQUARE) == pytest.approx(1600.0)
    assert polygon_area(SQUARE[::-1]) == pytest.approx(-1600.0)


def test_resample_closed_regular_arc_length():
    sq = np.array([[0, 0], [4, 0], [4, 4], [0, 4]], np.float32)
    r = resample_closed(sq, 8)
    assert r.dtype == np.float32 and r.shape == (8, 2)
    np.testing.assert_allclose(r, [[0, 0], [2, 0], [4, 0], [4, 2], [4, 4], [2, 4], [0, 4], [0, 2]], atol=1e-6)
    steps = np.hypot(*np.diff(np.vstack([r, r[:1]]), axis=0).T)
    np.testing.assert_allclose(steps, 2.0, atol=1e-6)
    circle = np.stack([np.cos(np.linspace(0, 2 * np.pi, 50, endpoint=False)),
                       np.sin(np.linspace(0, 2 * np.pi, 50, endpoint=False))], 1) * 10
    np.testing.assert_allclose(np.hypot(*resample_closed(circle, 17).T), 10.0, atol=0.05)
    np.testing.assert_allclose(resample_closed(sq, 1), [[0, 0]])
    with pytest.raises(ValueError):
        resample_closed(sq, 0)


# ---------------------------------------------------------------------- errors
@pytest.mark.parametrize("points, pattern", [
    ([[10, 10], [20, 20]], r"'ball'.* has 2 distinct point\(s\); an outline needs at least 3"),
    ([[10, 10], [10, 10], [10, 10], [10, 10]], r"'ball'.* has 1 distinct point"),
    ([[10, 10], [50, 50], [50, 10], [10, 50]], r"'ball'.* crosses itself: edge 0-1 meets edge 2-3 .*no two edges"),
    ([[10, 10], [50, 10], [30, 10]], r"'ball'.* encloses zero area"),
    ([[10, 10], [50, 10], [30, 10], [70, 10]], r"'ball'.* encloses zero area"),
    ([[10, 10], [50, 10], [30, "x"]], r"'ball'.*: point 2 is \[30, 'x'\]; each point must be \[x, y\] with two finite"),
    ([[10, 10], [50, 10], [30]], r"'ball'.*: point 2 is \[30\]"),
    ([[10, 10], [50, 10], [30, True]], r"'ball'.*: point 2 is \[30, True\]"),
    ([[10, 10], [50, 10], [30, float("nan")]], r"'ball'.*: point 2"),
    ("around the ball", r"'ball'.* is str .*give a list of \[x, y\] points"),
    ([[10, 10], [150, 10], [30, 40]], (r"'ball'.*: point 1 \(150, 10\) is far outside the 100x80 frame; "
                                       r"give points in the frame's pixels \(x 0..99, y 0..79")),
])
def test_bad_outline_errors_name_the_feature(tmp_path, points, pattern):
    with pytest.raises(OutlineError, match=pattern):
        load_outlines({"features": {"ball": points}}, image_size=(100, 80))
    p = tmp_path / "o.json"
    p.write_text(json.dumps({"features": {"ball": points}}, allow_nan=True))
    with pytest.raises(OutlineError, match=rf"in {str(p)!s}".replace("\\", "\\\\")):
        load_outlines(p, image_size=(100, 80))


def test_touching_non_adjacent_edges_count_as_crossing():
    # Vertex 3 lies on edge 0-1: not a simple polygon.
    with pytest.raises(OutlineError, match="crosses itself"):
        load_outlines({"features": {"arm": [[0, 0], [40, 0], [40, 30], [20, 0], [0, 30]]}})


def test_outline_error_is_a_value_error():
    assert issubclass(OutlineError, ValueError)


def test_malformed_json_names_file_and_position(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text('{"frame": 0, "features": {"ball": [[1, 2] [3, 4]]}}')
    with pytest.raises(OutlineError, match=r"bad\.json is not valid JSON \(line 1 column \d+: .*\); expected"):
        load_outlines(p)


@pytest.mark.parametrize("data, pattern", [
    ({"frame": 0}, r"must be an object \{\"frame\": F, \"features\""),
    ([1, 2], r"must be an object"),
    ({"features": {}}, r"\"features\" must be a non-empty object"),
    ({"features": {"ball": SQUARE}, "colour": 1}, r"unknown key\(s\) \['colour'\]"),
    ({"frame": -1, "features": {"ball": SQUARE}}, r"frame .* is -1; give \"frame\" as a non-negative integer"),
    ({"frame": 1.5, "features": {"ball": SQUARE}}, r"is 1.5"),
])
def test_bad_structure(tmp_path, data, pattern):
    with pytest.raises(OutlineError, match=pattern):
        load_outlines(write_json(tmp_path, data))


def test_frame_conflict_and_missing_names(tmp_path):
    p = write_json(tmp_path, {"frame": 4, "features": {"ball": SQUARE}})
    with pytest.raises(OutlineError, match=r"drawn in frame 4 but frame 9 was requested"):
        load_outlines(p, frame=9)
    with pytest.raises(OutlineError, match=r"feature\(s\) \['bat'\] have no outline in .*outlines\.json"):
        load_outlines(p, names=["ball", "bat"])


def test_missing_file_and_wrong_type(tmp_path):
    with pytest.raises(OutlineError, match=r"outline file '.*nope\.json' not found"):
        load_outlines(tmp_path / "nope.json")
    with pytest.raises(OutlineError, match=r"got int"):
        load_outlines(42)


def test_mask_errors(tmp_path):
    lab = label_image()
    p = tmp_path / "mask.png"
    cv2.imwrite(str(p), lab)
    with pytest.raises(OutlineError, match=r"feature 'net' \(id 3\) has no pixels in mask .*mask\.png; paint it "
                                           r"with value 3 or remove 'net' from names"):
        load_outlines(p, names=["ball", "box", "net"])
    with pytest.raises(OutlineError, match=r"has id 2 but names lists only 1 feature"):
        load_outlines(p, names=["ball"])
    with pytest.raises(OutlineError, match=r"repeat a name"):
        load_outlines(p, names=["ball", "ball"])
    with pytest.raises(OutlineError, match=r"is 160x120 but the frames are 320x240"):
        load_outlines(p, image_size=(320, 240))
    empty = tmp_path / "empty.png"
    cv2.imwrite(str(empty), np.zeros((20, 20), np.uint8))
    with pytest.raises(OutlineError, match=r"empty\.png is empty"):
        load_outlines(empty)
    line = np.zeros((40, 40), np.uint8)
    line[10, 5:30] = 1
    thin = tmp_path / "line.png"
    cv2.imwrite(str(thin), line)
    with pytest.raises(OutlineError, match=r"feature 'rope' \(id 1\) in mask .*line\.png has zero area"):
        load_outlines(thin, names=["rope"])
    colour = tmp_path / "colour.png"
    cv2.imwrite(str(colour), np.dstack([lab, lab * 0, lab]))
    with pytest.raises(OutlineError, match=r"colour image; save it as a single-channel PNG"):
        load_outlines(colour)
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"not a png")
    with pytest.raises(OutlineError, match=r"cannot read the mask image .*junk\.png"):
        load_outlines(junk)


# ---------------------------------------------------------------------- shrink-wrap
@pytest.mark.parametrize("kind, camera", [("bounce", "static"), ("crossing", "pan"), ("pendulum", "panzoom")])
def test_shrink_wrap_fits_synthetic_features(kind, camera):
    scene = make_scene(kind, camera=camera, noise=2.0, lighting=0.3)
    img, labels = scene.frame(0), scene.mask(0)
    size = (scene.width, scene.height)
    for k, name in enumerate(scene.truth.features):
        truth = labels == k + 1
        drawn = scene.outlines[name]
        before = iou(polygon_mask(drawn, size), truth)
        wrapped = shrink_wrap(img, drawn)
        after = iou(polygon_mask(wrapped, size), truth)
        assert wrapped.dtype == np.float32 and wrapped.ndim == 2 and 3 <= len(wrapped) <= 64
        assert before < 0.7, (name, before)  # the drawn outline is loose...
        assert after >= 0.95, (name, before, after)  # ...the wrapped one hugs the feature
        assert first_crossing(wrapped) is None


@pytest.mark.skipif(not (SOCCER / "masks" / "00000.png").exists(), reason="shared DAVIS data not present")
def test_shrink_wrap_on_real_davis_frame():
    img = cv2.imread(str(SOCCER / "frames" / "00000.jpg"))[:, :, ::-1].copy()
    truth = cv2.imread(str(SOCCER / "masks" / "00000.png"), cv2.IMREAD_GRAYSCALE) > 0
    grown = cv2.dilate(truth.astype(np.uint8), cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (17, 17)))
    contours, _ = cv2.findContours(grown, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    drawn = max(contours, key=cv2.contourArea).reshape(-1, 2).astype(np.float32)  # ~8 px outside the ball
    size = (img.shape[1], img.shape[0])
    before = iou(polygon_mask(drawn, size), truth)
    after = iou(polygon_mask(shrink_wrap(img, drawn), size), truth)
    assert before < 0.8
    assert after >= 0.88 and after > before + 0.1, (before, after)


def test_shrink_wrap_degenerate_inputs():
    img = np.full((60, 80, 3), 128, np.uint8)
    tiny = np.array([[10, 10], [14, 10], [12, 13]], np.float32)
    np.testing.assert_array_equal(shrink_wrap(img, tiny), tiny)  # too small for colour models: unchanged
    # Pure noise: no edge to find; the result keeps to the outline and keeps a real area.
    rng = np.random.default_rng(1)
    noisy = rng.integers(0, 255, (120, 160, 3), dtype=np.uint8)
    box = np.array([[20, 20], [140, 20], [140, 100], [20, 100]], np.float32)
    out = shrink_wrap(noisy, box)
    got, drawn = polygon_mask(out, (160, 120)), polygon_mask(box, (160, 120))
    assert got.sum() >= 0.2 * drawn.sum()
    assert (got & ~drawn).sum() <= 0.1 * got.sum()


def test_first_crossing_on_star_polygons():
    rng = np.random.default_rng(7)
    for _ in range(50):
        n = int(rng.integers(4, 30))
        ang = np.sort(rng.uniform(0, 2 * np.pi, n))
        rad = rng.uniform(5, 40, n)
        star = np.stack([100 + rad * np.cos(ang), 100 + rad * np.sin(ang)], 1)
        assert first_crossing(star) is None  # vertices in angular order about the centre: simple
        i, j = sorted(int(k) for k in rng.choice(n, 2, replace=False))
        if n >= 6 and 2 <= j - i <= n - 3:
            # Swapping two vertices of a convex polygon that are neither neighbours nor two apart
            # across the wrap makes chords (i-1, j) and (i, j+1), whose ends interleave: they cross.
            convex = np.stack([100 + 30 * np.cos(ang), 100 + 30 * np.sin(ang)], 1)
            convex[[i, j]] = convex[[j, i]]
            assert first_crossing(convex) is not None
