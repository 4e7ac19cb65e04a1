"""The tracking pipeline decodes a clip once for all its passes (one per feature, one for the
occlusion evidence), keeping decoded frames up to a byte budget."""

import numpy as np
import pytest

from mcflow.vision.pipeline import KeptFrames
from tests.vision.sources import Source


def _frames(n=6):
    return [np.full((4, 5, 3), t, np.uint8) for t in range(n)]


def test_each_frame_is_decoded_once_and_handed_out_read_only():
    src = Source(_frames())
    kept = KeptFrames(src)
    for _ in range(3):   # three passes, forward and backward
        got = [kept.get(t) for t in list(range(6)) + list(range(5, -1, -1))]
    assert src.calls == 6 and len(kept) == 6
    assert all(int(g[0, 0, 0]) == t for g, t in zip(got, list(range(6)) + list(range(5, -1, -1))))
    with pytest.raises(ValueError):
        got[0][0, 0, 0] = 9   # shared between passes: nobody may write into it


def test_frames_past_the_budget_are_decoded_again():
    src = Source(_frames())
    kept = KeptFrames(src, budget=3 * 4 * 5 * 3)   # room for three frames
    for _ in range(2):
        for t in range(6):
            assert int(kept.get(t)[0, 0, 0]) == t
    assert src.calls == 6 + 3
