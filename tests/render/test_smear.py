"""style: smear (mcflow.render.cells.smeared): a feature's cell averaged along its recent path, the
motion blur of a long exposure, on a constructed moving square."""

from __future__ import annotations

import numpy as np
import pytest

from mcflow.render.cells import Cell, outline_only, smeared
from tests.cues.builders import circle_track


def _square_cell(track, t, side=16):
    """A white opaque square cell centred on the track's position at t (camera still)."""
    cx, cy = track.centroid_at(t)
    x0, y0 = int(round(cx - side / 2)), int(round(cy - side / 2))
    rgba = np.full((side, side, 4), 255, np.uint8)
    return Cell("ball", 0, x0, y0, rgba, np.zeros((side, side), bool), np.eye(3), track.matrix(t))


@pytest.mark.parametrize("speed", [4.0, 12.0])
def test_a_smear_spreads_the_cell_over_its_last_frame_of_motion(speed):
    n = 20
    ft = circle_track(np.stack([30.0 + speed * np.arange(n), np.full(n, 40.0)], 1), 30.0)
    cell = _square_cell(ft, 10)
    contour = np.array([[0, 0], [400, 0], [400, 200], [0, 200]], np.float64)   # keeps the whole cell
    own = outline_only(cell, contour)
    x0, y0, rgba = smeared(cell, ft, 10, contour, 1.0, 16, (400, 120))
    alpha = rgba[..., 3].astype(np.float64)
    row = alpha[alpha.shape[0] // 2]
    assert rgba.shape[1] == pytest.approx(16 + speed, abs=2)               # the box reaches back one frame
    assert x0 == pytest.approx(cell.x0 - speed, abs=1.5)
    assert row.max() >= 0.97 * own[8, :, 3].max()                          # opaque where every copy is
    ramp = row[(row > 5) & (row < 0.9 * row.max())]
    assert len(ramp) >= int(speed) - 2                                      # and a ramp as long as the motion
    # premultiplied: colour never above alpha; the total coverage is the cell's own
    assert (rgba[..., :3] <= rgba[..., 3:]).all()
    assert alpha.sum() == pytest.approx(own[..., 3].astype(np.float64).sum(), rel=0.03)


def test_no_shutter_or_one_sample_is_the_cell_itself_and_lost_times_are_left_out():
    n = 20
    ft = circle_track(np.stack([30.0 + 6.0 * np.arange(n), np.full(n, 40.0)], 1), 30.0)
    cell = _square_cell(ft, 10)
    contour = np.array([[0, 0], [400, 0], [400, 200], [0, 200]], np.float64)
    for frames, samples in ((0.0, 8), (1.0, 1)):
        x0, y0, rgba = smeared(cell, ft, 10, contour, frames, samples, (400, 120))
        assert (x0, y0) == (cell.x0, cell.y0) and np.array_equal(rgba, outline_only(cell, contour))
    lost = np.zeros(n, bool)
    lost[9] = True
    import dataclasses

    gone = dataclasses.replace(ft, lost=lost)
    _, _, rgba = smeared(cell, gone, 10, contour, 1.0, 8, (400, 120))
    assert rgba.shape[1] <= 17        # only the time t itself is left: the frame before was lost
