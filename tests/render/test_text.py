"""Labels on diagnostic pictures (mcflow.render.text): drawn once, the halo ringing the very glyphs
(OpenCV spaces glyphs by stroke thickness, so a thicker copy underneath drifts and reads double)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from mcflow.render.text import halo_text


def _box(mask):
    ys, xs = np.nonzero(mask)
    return xs.min(), ys.min(), xs.max(), ys.max()


@pytest.mark.parametrize("text, scale", [("trails (410)", 0.6), ("chosen by the H-filter (38)", 0.5),
                                         ("ball d0 L0.93 occluded", 0.45), ("t=120", 0.5)])
def test_the_halo_rings_the_text_where_it_is(text, scale):
    img = np.full((60, 420, 3), 128, np.uint8)
    halo_text(img, text, (10, 36), scale, halo=2)
    ink = (img > 200).all(axis=2)
    dark = (img < 60).all(axis=2)
    assert ink.any() and dark.any()
    ix0, iy0, ix1, iy1 = _box(ink)
    dx0, dy0, dx1, dy1 = _box(dark)
    # the halo is the ink grown by 2 px (and a little for anti-aliasing) on every side, not shifted
    for grown, got in ((ix0 - 2, dx0), (iy0 - 2, dy0), (ix1 + 2, dx1), (iy1 + 2, dy1)):
        assert abs(got - grown) <= 1, (text, (ix0, iy0, ix1, iy1), (dx0, dy0, dx1, dy1))
    # and the text itself is where OpenCV puts it, once
    ref = np.zeros(img.shape[:2], np.uint8)
    cv2.putText(ref, text, (10, 36), cv2.FONT_HERSHEY_SIMPLEX, scale, 255, 1, cv2.LINE_AA)
    assert abs(_box(ref > 200)[2] - ix1) <= 1


def test_text_off_the_picture_draws_nothing_and_near_the_edge_is_clipped():
    img = np.full((20, 30, 3), 128, np.uint8)
    assert np.array_equal(halo_text(img.copy(), "x", (500, 500)), img)
    out = halo_text(img.copy(), "edge", (-5, 8), 0.5)
    assert out.shape == img.shape and (out != 128).any()
