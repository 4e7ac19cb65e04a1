"""RGB -> Y'CbCr for the H.264 writer: BT.709, limited ("tv"/MPEG) range, exact to the level.

Both conversions use the BT.709 luma weights (Kr = 0.2126, Kb = 0.0722)::

    E'y = 0.2126 R' + 0.7152 G' + 0.0722 B'      (R', G', B' in [0, 1])
    E'cb = (B' - E'y) / 1.8556,   E'cr = (R' - E'y) / 1.5748
    Y = 16 + 219 E'y,   Cb = 128 + 224 E'cb,   Cr = 128 + 224 E'cr      (rounded, 8 bits)

computed in integers, so every level is the correctly rounded one (Y's exact halves round up;
Cb and Cr have none) and the bytes are the same on every machine. With R, G, B in 0..255 and the
weights as whole ten-thousandths (2126, 7152, 722), each is a whole number over a whole number::

    Y  = (16 * 2550000 + 219 (2126 R + 7152 G + 722 B)) / 2550000
    Cb = 128 + 7 (-2126 R - 7152 G + 9278 B) / 147868.125    (224 / (18556 * 255) = 7 / 147868.125)
    Cr = 128 + 7 ( 7874 R - 7152 G -  722 B) / 125491.875    (224 / (15748 * 255) = 7 / 125491.875)

The 4:2:0 chroma filter (weights 1 2 1 on two rows, sum 8) keeps them whole: 8 x the
denominators, 1182945 and 1003935, are odd, so no chroma level is ever an exact half.

swscale is not used for this direction: PyAV's default RGB -> YUV is BT.601 whatever the stream
is tagged, and its 4:2:0 chroma siting is not where H.264 decoders read it (see
:func:`rgb_to_i420`).
"""
from __future__ import annotations

import numpy as np
from av.video.reformatter import Interpolation

__all__ = ["rgb_to_i420", "rgb_to_yuv444", "BT709", "RANGE_MPEG", "RANGE_JPEG", "WRITE_FLAGS", "READ_FLAGS",
           "MATRIX"]

BT709 = 1  # AVCOL_SPC/PRI/TRC_BT709
RANGE_MPEG, RANGE_JPEG = 1, 2
# AVColorSpace -> swscale matrix name; 5 (BT470BG) and 6 (SMPTE170M) are both BT.601.
MATRIX = {1: "ITU709", 4: "FCC", 5: "ITU601", 6: "ITU601", 7: "SMPTE240M", 9: "BT2020", 10: "BT2020"}
# ACCURATE_RND and BITEXACT keep conversions exact to the level and identical across runs. In
# FFmpeg 8, YUV -> RGB with ACCURATE_RND but without FULL_CHR_H_INT is off by ~2-3 levels
# (mid grey 128 reads back as 126), so the read path always adds FULL_CHR_H_INT.
WRITE_FLAGS = (Interpolation.BILINEAR | Interpolation.ACCURATE_RND | Interpolation.BITEXACT
               | Interpolation.FULL_CHR_H_INP)
READ_FLAGS = (Interpolation.BILINEAR | Interpolation.ACCURATE_RND | Interpolation.BITEXACT
              | Interpolation.FULL_CHR_H_INT)


# Whole-number numerators and denominators (see the module docstring); numerators stay below 2**31.
_Y = (465594, 1566288, 158118)           # 219 x (2126, 7152, 722)
_Y_DEN = 2550000
_Y_ADD = 16 * _Y_DEN + _Y_DEN // 2      # + a half: round half up
_CB = (-2126 * 7, -7152 * 7, 9278 * 7)   # per unit of the filter's weight (8 = one whole pixel)
_CR = (7874 * 7, -7152 * 7, -722 * 7)
_CB_DEN, _CR_DEN = 1182945, 1003935       # 8 x 147868.125 and 8 x 125491.875, odd


def _luma(r: np.ndarray, g: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Y of int32 planes R, G, B, uint8."""
    acc = r * _Y[0]
    acc += g * _Y[1]
    acc += b * _Y[2]
    acc += _Y_ADD
    acc //= _Y_DEN
    return acc.astype(np.uint8)


def _chroma(r: np.ndarray, g: np.ndarray, b: np.ndarray, weights: tuple, den: int) -> np.ndarray:
    """Cb or Cr of int32 planes of RGB sums whose weights add up to 8 per value, uint8."""
    acc = r * weights[0]
    acc += g * weights[1]
    acc += b * weights[2]
    acc += 128 * den + den // 2     # den is odd: round to nearest, never a tie
    acc //= den
    return acc.astype(np.uint8)


def _planes(rgb: np.ndarray) -> np.ndarray:
    """(3, H, W) int32, each plane contiguous (arithmetic on them is several times faster)."""
    return np.asarray(rgb).transpose(2, 0, 1).astype(np.int32, order="C")


def rgb_to_yuv444(rgb: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 RGB (any H, W) -> (3, H, W) uint8 planar Y, Cb, Cr, BT.709 limited range.

    No chroma subsampling: every pixel keeps its own colour, so odd sizes need no padding.
    """
    c = _planes(rgb)
    c8 = c * 8
    return np.stack([_luma(*c), _chroma(*c8, _CB, _CB_DEN), _chroma(*c8, _CR, _CR_DEN)])


def rgb_to_i420(rgb: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 RGB (H, W even) -> (3H/2, W) uint8 I420, BT.709 limited range.

    Chroma is sited as H.264 and MPEG-2 expect ("left": co-sited with the even luma
    columns, between the two rows): a [1 2 1]/4 filter across, a mean of two rows down.
    swscale's RGB -> yuv420p averages pixel pairs instead (chroma between the columns),
    which decoders then read half a pixel to the left: colour edges moved 0.5 px per
    round trip.  Here they stay put.  The filter is linear, so it runs on R, G and B, at
    half height, before the chroma weights.
    """
    c = _planes(rgb)
    _, h, w = c.shape
    out = np.empty((h * 3 // 2, w), np.uint8)
    out[:h] = _luma(*c)
    v = c[:, 0::2] + c[:, 1::2]                              # rows 2j, 2j+1 (weight 1 each)
    even, odd = v[:, :, 0::2], v[:, :, 1::2]
    s = even * 2                                           # columns 2k-1, 2k, 2k+1 -> at 2k: 1 2 1
    s += odd
    s[:, :, 0] += even[:, :, 0]                            # column -1 is column 0 (edge repeated)
    s[:, :, 1:] += odd[:, :, :-1]
    n = (h // 2) * (w // 2)
    out[h:].reshape(-1)[:n] = _chroma(*s, _CB, _CB_DEN).reshape(-1)
    out[h:].reshape(-1)[n:] = _chroma(*s, _CR, _CR_DEN).reshape(-1)
    return out
