"""The tracking benchmarks' metric and loader helpers (bench/trackbench.py)."""

from __future__ import annotations

import importlib.util
import json
import math
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[2] / "bench" / "trackbench.py"
_spec = importlib.util.spec_from_file_location("trackbench", BENCH)
tb = sys.modules.setdefault("trackbench", importlib.util.module_from_spec(_spec))
if not hasattr(tb, "DATA"):  # dataclasses look their module up in sys.modules while it executes
    _spec.loader.exec_module(tb)

needs_data = pytest.mark.skipif(not (tb.DATA / "davis_soccerball" / "centers.csv").exists(),
                                reason="../shared/data is not present")


def test_center_errors_and_stats():
    pred = np.array([[0.0, 0.0], [3.0, 4.0], [np.nan, 1.0], [10.0, 10.0]])
    gt = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 1.0], [np.nan, np.nan]])
    err = tb.center_errors(pred, gt)
    assert err[:2].tolist() == [0.0, 5.0]
    assert np.isnan(err[2:]).all()
    st = tb.error_stats(np.array([1.0, 2.0, 3.0, 4.0, np.nan, 100.0]))
    assert st["n"] == 5 and st["median"] == 3.0
    assert st["p95"] == pytest.approx(np.percentile([1, 2, 3, 4, 100], 95))
    assert tb.error_stats(np.array([np.nan])) == {"median": None, "p95": None, "n": 0}


def test_lost_frames_threshold_is_max_of_floor_and_half_diagonal():
    err = np.array([19.0, 21.0, 49.0, 51.0, np.nan, 1.0])
    diag = np.array([10.0, 10.0, 100.0, 100.0, 100.0, 100.0])
    failed = np.array([False, False, False, False, True, True])
    assert tb.lost_frames(err, diag).tolist() == [False, True, False, True, False, False]
    # A reported failure counts where GT exists, never where it does not.
    assert tb.lost_frames(err, diag, failed).tolist() == [False, True, False, True, False, True]
    assert tb.lost_frames(np.array([25.0]), np.array([np.nan])).tolist() == [True]


def test_box_iou():
    a = np.array([0.0, 0.0, 10.0, 10.0])
    assert tb.box_iou(a, a) == 1.0
    assert tb.box_iou(a, [5.0, 0.0, 10.0, 10.0]) == pytest.approx(50 / 150)
    assert tb.box_iou(a, [20.0, 20.0, 5.0, 5.0]) == 0.0
    many = tb.box_iou(np.array([a, a, [np.nan] * 4]), np.array([[0, 0, 5, 10], [2, 2, 6, 6], a]))
    assert many[:2] == pytest.approx([0.5, 0.36])
    assert np.isnan(many[2])


def test_polygon_mask_takes_pixel_centres_inside():
    square = np.array([[1.5, 1.5], [5.5, 1.5], [5.5, 5.5], [1.5, 5.5]])
    m = tb.polygon_mask(square, 10, 12)
    assert m.shape == (10, 12) and m.sum() == 16
    assert np.argwhere(m).min(0).tolist() == [2, 2] and np.argwhere(m).max(0).tolist() == [5, 5]
    # Concave (an L) and clipped at the border.
    ell = np.array([[-5.0, -5.0], [4.5, -5.0], [4.5, 1.5], [1.5, 1.5], [1.5, 4.5], [-5.0, 4.5]])
    assert tb.polygon_mask(ell, 8, 8).sum() == 5 * 2 + 2 * 3
    a = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    disc = tb.polygon_mask(np.c_[50 + 30 * np.cos(a), 40 + 30 * np.sin(a)], 80, 100)
    assert disc.sum() == pytest.approx(math.pi * 900, rel=0.01)
    assert not tb.polygon_mask(square[:2], 10, 10).any()


def test_mask_iou():
    a = np.zeros((4, 4), bool)
    b = np.zeros((4, 4), bool)
    a[:2] = True
    b[1:3] = True
    assert tb.mask_iou(a, b) == pytest.approx(4 / 12)
    assert tb.mask_iou(a, a) == 1.0
    assert tb.mask_iou(np.zeros((2, 2), bool), np.zeros((2, 2), bool)) == 0.0


def test_segments_cross():
    assert not tb.segments_cross(np.array([[0, 0], [4, 0], [4, 4], [0, 4]]))
    assert tb.segments_cross(np.array([[0, 0], [4, 4], [4, 0], [0, 4]]))


def test_outline_from_mask_is_a_rough_dilated_polygon():
    mask = np.zeros((160, 200), np.uint8)
    cv2.circle(mask, (100, 80), 30, 1, -1)
    mask[5:8, 5:8] = 1  # a speck: only the largest component is outlined
    poly = tb.outline_from_mask(mask)
    assert poly.dtype == np.float32 and 20 <= len(poly) <= 40
    assert not tb.segments_cross(poly)
    inside = tb.polygon_mask(poly, 160, 200)
    assert inside[mask.astype(bool) & (np.arange(200)[None] > 50)].all()  # covers the whole disc
    assert not inside[:20, :20].any()
    r = np.hypot(poly[:, 0] - 100, poly[:, 1] - 80)
    assert 34.0 <= r.min() and r.max() <= 36.5  # ~5 px outside the 30 px disc
    assert tb.polygon_box(poly, 200, 160) == (65, 45, 71, 71)
    with pytest.raises(ValueError, match="empty"):
        tb.outline_from_mask(np.zeros((5, 5), np.uint8))


def test_polygon_box_clips_to_the_image():
    assert tb.polygon_box(np.array([[-3.2, 2.5], [9.7, 12.0]]), 8, 10) == (0, 2, 8, 8)


def test_homography_gap():
    shift = np.eye(3)
    shift[:2, 2] = [3.0, 4.0]
    gap = tb.homography_gap(np.stack([np.eye(3), shift]), np.stack([np.eye(3), np.eye(3)]), 64, 48)
    assert gap == pytest.approx([0.0, 5.0])


def test_jsonable_and_table(tmp_path):
    obj = {"a": np.float32(1.5), "b": np.array([1.0, np.nan]), "c": (np.int64(3), np.bool_(True))}
    path = tb.write_json(tmp_path / "r" / "x.json", obj)
    assert json.loads(path.read_text()) == {"a": 1.5, "b": [1.0, None], "c": [3, True]}
    text = tb.format_table(["name", "v"], [["ab", "1.0"], ["c", "10.5"]]).splitlines()
    assert text == ["name     v", "----  ----", "ab     1.0", "c     10.5"]
    assert tb.fmt(None) == "-" and tb.fmt(float("nan")) == "-" and tb.fmt(2.345, ".2f") == "2.35"


@needs_data
def test_load_clip_gt_soccerball():
    gt = tb.load_clip_gt(tb.DATA / "davis_soccerball")
    assert (gt.frames, gt.width, gt.height, gt.quality) == (48, 854, 480, "human")
    assert gt.centers[0].tolist() == [771.88, 354.14]
    assert gt.boxes[0].tolist() == [710, 301, 125, 106]
    assert gt.present.all() and gt.diag[0] == pytest.approx(math.hypot(125, 106))
    m = gt.mask(0)
    assert m.shape == (480, 854) and m.dtype == bool
    # The CSV box is the mask's tight box, and the centre its centroid.
    assert cv2.boundingRect(m.astype(np.uint8)) == (710, 301, 125, 106)
    ys, xs = np.nonzero(m)
    assert [xs.mean(), ys.mean()] == pytest.approx(gt.centers[0], abs=0.01)
    assert tb.outline_frame(gt) == 0
    assert gt.mask(999) is None


@needs_data
def test_load_clip_gt_pingpong_status_and_missing_frames():
    gt = tb.load_clip_gt(tb.DATA / "pingpong_bounce")
    assert gt.frames == 157 and gt.status[0] == "held_in_hand_amodal_circle_fit"
    assert gt.quality == "auto"
    assert tb.outline_frame(gt) == 9
    assert gt.present[:134].all() and not gt.present[134:].any()
    assert np.isnan(gt.boxes[140]).all()


@needs_data
def test_tennis_homographies_map_frames_to_frame_0():
    h = tb.load_homographies_txt(tb.DATA / "davis_tennis" / "homographies.txt")
    assert h.shape == (70, 3, 3)
    assert h[0] == pytest.approx(np.eye(3))
    raw = np.array((tb.DATA / "davis_tennis" / "homographies.txt").read_text().splitlines()[3].split(), float)
    assert h[1] @ raw.reshape(3, 3) == pytest.approx(np.eye(3), abs=1e-9)
    # The camera pans right ~15 px/frame: frame-69 pixels sit far to the right in frame 0.
    assert abs(h[69][0, 2]) > 100
