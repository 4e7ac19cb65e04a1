"""The background plate (paper Sec. 4.4) against the synthetic scenes' exact clean plates."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from mcflow.synth import make_scene
from mcflow.vision.plate import fill_plate, neighbours


def test_neighbours_alternate_and_stay_in_the_clip():
    assert neighbours(3, 6) == [4, 2, 5, 1, 0]
    assert neighbours(0, 4) == [1, 2, 3]
    assert neighbours(5, 10, reach=2) == [6, 4, 7, 3]
    assert neighbours(0, 1) == []


@pytest.mark.parametrize("kind,camera,seed", [("bounce", "pan", 1), ("crossing", "pan", 3), ("pendulum", "panzoom", 2)])
def test_filled_holes_match_the_clean_plate(kind, camera, seed):
    """Mean absolute error over the filled region <= 6 levels, 99th percentile <= 30 (issue 11)."""
    sc = make_scene(kind, width=192, height=112, frames=40, seed=seed, camera=camera)
    hom = np.asarray(sc.truth.camera, np.float64)
    errs = []
    for t in (5, 20, 34):
        p = fill_plate(t, sc.frame, hom, lambda k: ~sc.static_mask(k), margin=1)
        assert p.hole.any() and p.image.dtype == np.uint8 and p.image.shape == sc.frame(t).shape
        # the clean plate keeps what is not a feature (a pendulum's string, drawn through the bob
        # too): judge off it
        string = np.zeros(p.hole.shape, np.uint8)
        if kind == "pendulum":
            p0, p1 = sc._string(t)
            cv2.line(string, p0, p1, 1, sc._string_width + 6, cv2.LINE_8, 4)  # 4 fractional bits
        filled = p.hole & ~p.inpainted & (string == 0)
        err = np.abs(p.image.astype(np.int16) - sc.plate(t).astype(np.int16)).max(axis=2)
        errs.append(err[filled])
        # outside the hole the frame is untouched
        assert np.array_equal(p.image[~p.hole], sc.frame(t)[~p.hole])
    e = np.concatenate(errs)
    assert e.mean() <= 6.0 and np.percentile(e, 99) <= 30, (e.mean(), np.percentile(e, 99))


def test_a_region_no_frame_shows_is_inpainted_and_reported():
    """A 'feature' that never moves off its patch in a static clip: nothing shows what is behind
    it, so the whole hole is inpainted, and the share says so."""
    sc = make_scene("bounce", width=128, height=96, frames=12, seed=0, camera="static")
    hom = np.asarray(sc.truth.camera, np.float64)
    box = np.zeros((96, 128), bool)
    box[30:50, 40:70] = True
    p = fill_plate(6, sc.frame, hom, lambda k: box, margin=0)
    assert p.inpainted_share == 1.0 and p.frames_used == 11
    assert np.array_equal(p.image[~box], sc.frame(6)[~box])
    # no hole at all: the frame itself, nothing used
    q = fill_plate(6, sc.frame, hom, lambda k: np.zeros((96, 128), bool))
    assert q.inpainted_share == 0.0 and q.frames_used == 0 and np.array_equal(q.image, sc.frame(6))
