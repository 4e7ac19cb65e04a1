"""RGB -> Y'CbCr (mcflow.io.yuv) is the correctly rounded BT.709 value at every level: checked against
exact rational arithmetic from the standard's formulas, for any pixels, 4:4:4 and 4:2:0."""

from __future__ import annotations

import math
from fractions import Fraction as F

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from mcflow.io.yuv import rgb_to_i420, rgb_to_yuv444

KR, KB = F(2126, 10000), F(722, 10000)


def exact(r, g, b):
    """E'y, E'cb, E'cr of one pixel as fractions (R', G', B' = level / 255)."""
    r, g, b = F(int(r), 255), F(int(g), 255), F(int(b), 255)
    ey = KR * r + (1 - KR - KB) * g + KB * b
    return ey, (b - ey) / (2 * (1 - KB)), (r - ey) / (2 * (1 - KR))


def level(v: F) -> int:
    """Nearest whole level, an exact half rounded up (only Y can have one)."""
    return math.floor(v + F(1, 2))


def check_444(rgb):
    yuv = rgb_to_yuv444(rgb)
    for y in range(rgb.shape[0]):
        for x in range(rgb.shape[1]):
            ey, cb, cr = exact(*rgb[y, x])
            assert yuv[:, y, x].tolist() == [level(16 + 219 * ey), level(128 + 224 * cb), level(128 + 224 * cr)]


@settings(max_examples=60, deadline=None)
@given(arrays(np.uint8, st.tuples(st.integers(1, 5), st.integers(1, 6), st.just(3))))
def test_444_is_exact(rgb):
    check_444(rgb)


@settings(max_examples=60, deadline=None)
@given(arrays(np.uint8, st.tuples(st.integers(1, 3).map(lambda n: 2 * n), st.integers(1, 4).map(lambda n: 2 * n),
                                  st.just(3))))
def test_420_is_exact_with_left_sited_chroma(rgb):
    h, w = rgb.shape[:2]
    out = rgb_to_i420(rgb)
    ey = np.array([[exact(*rgb[y, x])[0] for x in range(w)] for y in range(h)], object)
    assert out[:h].tolist() == [[level(16 + 219 * v) for v in row] for row in ey]
    cb = out[h:].reshape(-1)[: h * w // 4].reshape(h // 2, w // 2)
    cr = out[h:].reshape(-1)[h * w // 4:].reshape(h // 2, w // 2)
    for j in range(h // 2):
        for k in range(w // 2):
            # a mean of rows 2j and 2j+1; across, 1 2 1 on columns 2k-1, 2k, 2k+1 (column -1 is column 0)
            cols = [max(2 * k - 1, 0), 2 * k, 2 * k + 1]
            acc = [F(0), F(0)]
            for y in (2 * j, 2 * j + 1):
                for x, wt in zip(cols, (1, 2, 1)):
                    _, b, r = exact(*rgb[y, x])
                    acc[0] += wt * b / 8
                    acc[1] += wt * r / 8
            assert [cb[j, k], cr[j, k]] == [level(128 + 224 * acc[0]), level(128 + 224 * acc[1])]


def test_extremes_and_a_large_frame_stay_in_range():
    rgb = np.zeros((4, 4, 3), np.uint8)
    rgb[0] = 255
    rgb[1, :, 0] = 255
    rgb[2, :, 2] = 255
    check_444(rgb)
    big = np.random.default_rng(1).integers(0, 256, (64, 96, 3), dtype=np.uint8)
    out = rgb_to_i420(big)
    assert out[:64].min() >= 16 and out[:64].max() <= 235 and out[64:].min() >= 16 and out[64:].max() <= 240
