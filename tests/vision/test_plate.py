"""The background plate (paper Sec. 4.4) against the synthetic scenes' exact clean plates."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mcflow.synth import make_scene
from mcflow.vision.plate import Patch, apply_patch, backwards, decode_patch, encode_patch, fill_plates


def _plates(sc, features_at, n=None, **kw):
    n = sc.frames if n is None else n
    return dict(fill_plates(sc.frame, n, np.asarray(sc.truth.camera, np.float64), features_at, **kw))


@pytest.mark.parametrize("kind,camera,seed", [("bounce", "pan", 1), ("crossing", "pan", 3), ("pendulum", "panzoom", 2),
                                              ("crossing", "panzoom", 5)])
def test_filled_holes_match_the_clean_plate(kind, camera, seed):
    """Mean absolute error over the filled region <= 6 levels, 99th percentile <= 30 (issue 11)."""
    sc = make_scene(kind, width=192, height=112, frames=40, seed=seed, camera=camera)
    plates = _plates(sc, lambda k: ~sc.static_mask(k), margin=1)
    assert sorted(plates) == list(range(40))
    errs = []
    for t in (0, 5, 20, 34, 39):
        p = plates[t]
        hole = np.zeros((112, 192), bool)
        hole[p.y0:p.y0 + p.mask.shape[0], p.x0:p.x0 + p.mask.shape[1]] = p.mask
        assert hole.any() and p.inpainted <= 0.15 * p.mask.sum()   # a pendulum's pivot end is never shown
        img = apply_patch(sc.frame(t), p)
        # the clean plate keeps what is not a feature (a pendulum's string, drawn through the bob
        # too): judge off it
        string = np.zeros(hole.shape, np.uint8)
        if kind == "pendulum":
            p0, p1 = sc._string(t)
            cv2.line(string, p0, p1, 1, sc._string_width + 6, cv2.LINE_8, 4)  # 4 fractional bits
        err = np.abs(img.astype(np.int16) - sc.plate(t).astype(np.int16)).max(axis=2)
        errs.append(err[hole & (string == 0)])
        # outside the hole the frame is untouched
        assert np.array_equal(img[~hole], sc.frame(t)[~hole])
    e = np.concatenate(errs)
    assert e.mean() <= 6.0 and np.percentile(e, 99) <= 30, (e.mean(), np.percentile(e, 99))


def test_each_pixel_comes_from_the_nearest_frame_that_shows_it():
    """A static camera and a box that jumps: frame t's hole is shown by t+3 and by t-5 only, so it
    is filled from t+3 (3 frames away); with reach 2 nothing is near enough and it is inpainted."""
    sc = make_scene("bounce", width=96, height=64, frames=12, seed=0, camera="static")
    frames = [np.full((64, 96, 3), 10 * k, np.uint8) for k in range(12)]
    box = np.zeros((64, 96), bool)
    box[20:30, 30:50] = True
    covered = {k for k in range(12) if k not in (1, 9)}   # only frames 1 and 9 show the box's patch
    plates = dict(fill_plates(frames.__getitem__, 12, np.asarray(sc.truth.camera, np.float64),
                              lambda k: box if k in covered else np.zeros_like(box), margin=0))
    p = plates[6]
    assert p.inpainted == 0 and p.reach_used == 3
    assert np.all(p.pixels[p.mask] == 90)                  # frame 9's colour
    assert np.all(plates[4].pixels[plates[4].mask] == 10)  # 4: frame 1 (3 back) is nearer than 9 (5 on)
    assert np.all(plates[5].pixels[plates[5].mask] == 90)  # 5: 4 either way, the later one wins
    assert plates[1].mask.size == 0 and plates[9].mask.size == 0
    near = dict(fill_plates(frames.__getitem__, 12, np.asarray(sc.truth.camera, np.float64),
                            lambda k: box if k in covered else np.zeros_like(box), margin=0, reach=2))
    assert near[6].inpainted == int(box.sum()) and near[2].inpainted == 0


def test_a_region_no_frame_shows_is_inpainted_and_reported():
    """A 'feature' that never moves off its patch in a static clip: nothing shows what is behind
    it, so the whole hole is inpainted, and the count says so."""
    sc = make_scene("bounce", width=128, height=96, frames=12, seed=0, camera="static")
    box = np.zeros((96, 128), bool)
    box[30:50, 40:70] = True
    plates = _plates(sc, lambda k: box, margin=0)
    p = plates[6]
    assert p.inpainted == int(box.sum()) and p.reach_used == 0
    img = apply_patch(sc.frame(6), p)
    assert np.array_equal(img[~box], sc.frame(6)[~box])
    # no hole at all: empty patches, the frame itself
    q = _plates(sc, lambda k: np.zeros((96, 128), bool))
    assert all(p.mask.size == 0 for p in q.values()) and np.array_equal(apply_patch(sc.frame(6), q[6]), sc.frame(6))


def test_frames_are_read_forwards_then_backwards_in_forward_blocks():
    reads = []

    def get(k):
        reads.append(k)
        return np.full((2, 2, 3), k, np.uint8)

    out = [(t, int(f[0, 0, 0])) for t, f in backwards(get, 10, block=4)]
    assert out == [(t, t) for t in range(9, -1, -1)]
    assert reads == [6, 7, 8, 9, 2, 3, 4, 5, 0, 1]


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 40), st.integers(0, 30), st.integers(0, 12), st.integers(0, 12), st.integers(0, 2**32 - 1))
def test_a_patch_survives_its_bytes(x0, y0, h, w, seed):
    rng = np.random.default_rng(seed)
    mask = rng.random((h, w)) < 0.6
    pixels = np.where(mask[..., None], rng.integers(0, 256, (h, w, 3)), 0).astype(np.uint8)
    p = Patch(x0, y0, mask, pixels, int(rng.integers(0, 100)), int(rng.integers(0, 60)))
    q = decode_patch(encode_patch(p))
    assert (q.x0, q.y0, q.inpainted, q.reach_used) == (p.x0, p.y0, p.inpainted, p.reach_used)
    assert np.array_equal(q.mask, p.mask) and np.array_equal(q.pixels, p.pixels)
    with pytest.raises(ValueError):
        decode_patch(encode_patch(p)[:-3] + b"xyz")
