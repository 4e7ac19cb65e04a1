"""Feature cells and the cell compositor (paper Sec. 4.4): mattes, order, occluders on top, and a
cut-and-put-back round trip that changes nothing."""

from __future__ import annotations

import cv2
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mcflow.render.cells import Cell, composite_cells, matte
from mcflow.vision.polygons import polygon_mask


@settings(max_examples=60, deadline=None)
@given(st.floats(20, 60), st.floats(20, 40), st.floats(5, 18), st.floats(5, 15), st.floats(0, 3.14))
def test_a_matte_holds_the_polygon_area(cx, cy, a, b, phi):
    ang = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    poly = np.stack([cx + a * np.cos(ang) * np.cos(phi) - b * np.sin(ang) * np.sin(phi),
                     cy + a * np.cos(ang) * np.sin(phi) + b * np.sin(ang) * np.cos(phi)], axis=1)
    x0, y0, alpha = matte(poly, (80, 60))
    area = cv2.contourArea(poly.astype(np.float32))
    perimeter = cv2.arcLength(poly.astype(np.float32), True)
    assert abs(alpha.sum() / 255.0 - area) <= 0.1 * perimeter + 1.0
    # inside, well away from the edge, full; outside, nothing
    full = np.zeros((60, 80), np.uint8)
    full[y0:y0 + alpha.shape[0], x0:x0 + alpha.shape[1]] = alpha
    inside = cv2.erode(polygon_mask(poly, (80, 60)).astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
    outside = cv2.dilate(polygon_mask(poly, (80, 60)).astype(np.uint8), np.ones((3, 3), np.uint8)) == 0
    assert (full[inside] == 255).all() and (full[outside] == 0).all()


def test_a_pixel_aligned_square_has_a_hard_matte():
    sq = np.array([[9.5, 9.5], [19.5, 9.5], [19.5, 19.5], [9.5, 19.5]])
    x0, y0, alpha = matte(sq, (40, 40))
    full = np.zeros((40, 40), np.uint8)
    full[y0:y0 + alpha.shape[0], x0:x0 + alpha.shape[1]] = alpha
    assert (full[10:20, 10:20] == 255).all() and full.sum() == 100 * 255
    assert matte(np.array([[1.0, 1.0], [2.0, 2.0]]), (40, 40)) is None            # not a polygon
    assert matte(sq + 100, (40, 40)) is None                                      # off the frame


def _cell(name, depth, x0, y0, colour, size, alpha=255, front=None):
    h, w = size
    rgba = np.zeros((h, w, 4), np.uint8)
    rgba[..., :3] = np.round(np.array(colour) * alpha / 255.0)
    rgba[..., 3] = alpha
    return Cell(name, depth, x0, y0, rgba, np.zeros((h, w), bool) if front is None else front, np.eye(3), np.eye(3))


def test_cells_go_back_furthest_first_and_occluders_stay_on_top():
    frame = np.full((30, 30, 3), 100, np.uint8)
    plate = np.full((30, 30, 3), 10, np.uint8)
    far = _cell("far", 1, 5, 5, (200, 0, 0), (10, 10))
    front = np.zeros((10, 10), bool)
    front[0, 0] = True
    near = _cell("near", 0, 10, 10, (0, 200, 0), (10, 10), front=front)
    layer = np.zeros((30, 30, 4), np.uint8)
    layer[10, 10] = (255, 255, 255, 255)        # a cue over the occluding pixel
    layer[12, 12] = (255, 255, 255, 255)        # and one over the near cell
    out = composite_cells(plate, [far, near], layer, frame)
    assert tuple(out[6, 6]) == (200, 0, 0)      # the far cell over the plate
    assert tuple(out[14, 14]) == (0, 200, 0)    # the near one over the far one
    assert tuple(out[12, 12]) == (255, 255, 255)
    assert tuple(out[10, 10]) == (100, 100, 100)   # the occluder: the frame, over everything
    assert tuple(out[25, 25]) == (10, 10, 10)      # elsewhere the plate


def test_cutting_out_and_putting_back_changes_nothing_off_the_soft_edge():
    from mcflow.render.cells import cut_cells

    rng = np.random.default_rng(3)
    frame = rng.integers(0, 256, (60, 80, 3), dtype=np.uint8)
    plate = frame.copy()
    poly = np.array([[20.3, 14.8], [51.2, 18.1], [47.9, 44.6], [18.8, 40.2]])

    class Track:      # the least of a FeatureTrack that cut_cells reads
        lost = np.zeros(1, bool)

        def __len__(self):
            return 1

        def contour(self, t, hom):
            return poly

        def matrix(self, t):
            return np.eye(3)

    class Tracks:
        frames, homographies, features = 1, np.eye(3)[None], {"a": Track()}

    hole = cv2.dilate(polygon_mask(poly, (80, 60)).astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
    plate[hole] = 0                                 # the plate differs from the frame in the hole
    (cell,) = cut_cells(frame, Tracks(), 0, margin=2)
    out = composite_cells(plate, [cell], None, frame)
    assert np.abs(out.astype(int) - frame.astype(int)).max() <= 1
    # without the margin, only the soft edge of the matte shows the plate
    (bare,) = cut_cells(frame, Tracks(), 0)
    out = composite_cells(plate, [bare], None, frame)
    a = np.zeros((60, 80), np.uint8)
    a[bare.box] = bare.rgba[..., 3]
    soft = cv2.dilate(((a > 0) & (a < 255)).astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    ok = ~soft & ~(hole & (a == 0))                 # off the edge, and not hole the cell leaves open
    assert np.abs(out.astype(int) - frame.astype(int))[ok].max() <= 1
