"""Shrink-wrap leaves a good outline alone and snaps a rough one to its feature (issue 13, item 4),
on the textured discs of the synthetic scenes: the wrapped outline's centroid against the
centroid of the feature's true (rendered) mask."""

import cv2
import numpy as np
import pytest

from mcflow.synth import make_scene
from mcflow.vision.polygons import shrink_wrap
from mcflow.vision.tracks import polygon_centroid


def _disc(kind, seed, name):
    sc = make_scene(kind, width=640, height=360, frames=4, seed=seed)
    mask = (sc.mask(0) == sc.truth.features.index(name) + 1).astype(np.uint8)
    ys, xs = np.nonzero(mask)
    return sc, sc.frame(0), mask, np.array([xs.mean(), ys.mean()])


def _outline(mask):
    cnts, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    return max(cnts, key=cv2.contourArea).reshape(-1, 2).astype(np.float32)


def _shift(img, poly, centre):
    return float(np.hypot(*(polygon_centroid(shrink_wrap(img, poly)) - centre)))


@pytest.mark.parametrize("kind,name", [("bounce", "ball"), ("pendulum", "bob")])
@pytest.mark.parametrize("seed", [0, 1, 2, 5])
def test_an_exact_outline_stays_and_a_rough_one_snaps_within_a_pixel(kind, name, seed):
    sc, img, mask, centre = _disc(kind, seed, name)
    assert _shift(img, _outline(mask), centre) <= 0.3, "the exact outline is left where it is"
    dilated = cv2.dilate(mask, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (17, 17)))
    assert _shift(img, _outline(dilated), centre) <= 1.0, "the outline dilated by 8 px"
    r = 1.42 * np.sqrt(mask.sum() / np.pi) + 3.0
    a = np.arange(8) * np.pi / 4 + 0.3
    octagon = (sc.truth.center[name][0] + r * np.stack([np.cos(a), np.sin(a)], axis=1)).astype(np.float32)
    assert _shift(img, octagon, centre) <= 1.0, "an 8-point polygon drawn round it"


def test_background_running_in_across_a_rough_outline_is_cut_at_the_feature_edge():
    # a pink background patch touches this ball (pink-spotted) and runs out to the rough outline:
    # GrabCut alone gives it to the ball and moves the centroid 2.6 px
    sc, img, mask, centre = _disc("twins", 2, "twin_b")
    dilated = cv2.dilate(mask, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (17, 17)))
    assert _shift(img, _outline(dilated), centre) <= 0.3
