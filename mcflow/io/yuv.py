"""RGB -> Y'CbCr for the H.264 writer: BT.709, limited ("tv"/MPEG) range, exact to the level.

Both conversions use the BT.709 luma weights (Kr = 0.2126, Kb = 0.0722)::

    E'y = 0.2126 R' + 0.7152 G' + 0.0722 B'      (R', G', B' in [0, 1])
    E'cb = (B' - E'y) / 1.8556,   E'cr = (R' - E'y) / 1.5748
    Y = 16 + 219 E'y,   Cb = 128 + 224 E'cb,   Cr = 128 + 224 E'cr      (rounded, 8 bits)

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


def _bt709(rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """E'y, E'cb, E'cr (float32) of (H, W, 3) uint8 RGB."""
    f = rgb.astype(np.float32) * (1.0 / 255.0)
    r, g, b = f[..., 0], f[..., 1], f[..., 2]
    ey = 0.2126 * r + 0.7152 * g + 0.0722 * b
    return ey, (b - ey) / 1.8556, (r - ey) / 1.5748


def _quantise(plane: np.ndarray, offset: float, scale: float) -> np.ndarray:
    return np.clip(np.rint(offset + scale * plane), 0, 255).astype(np.uint8)


def rgb_to_yuv444(rgb: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 RGB (any H, W) -> (3, H, W) uint8 planar Y, Cb, Cr, BT.709 limited range.

    No chroma subsampling: every pixel keeps its own colour, so odd sizes need no padding.
    """
    ey, cb, cr = _bt709(rgb)
    return np.stack([_quantise(ey, 16.0, 219.0), _quantise(cb, 128.0, 224.0), _quantise(cr, 128.0, 224.0)])


def rgb_to_i420(rgb: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 RGB (H, W even) -> (3H/2, W) uint8 I420, BT.709 limited range.

    Chroma is sited as H.264 and MPEG-2 expect ("left": co-sited with the even luma
    columns, between the two rows): a [1 2 1]/4 filter across, a mean of two rows down.
    swscale's RGB -> yuv420p averages pixel pairs instead (chroma between the columns),
    which decoders then read half a pixel to the left: colour edges moved 0.5 px per
    round trip.  Here they stay put.
    """
    ey, cb, cr = _bt709(rgb)
    h, w = ey.shape
    out = np.empty((h * 3 // 2, w), np.uint8)
    out[:h] = _quantise(ey, 16.0, 219.0)
    for i, c in enumerate((cb, cr)):
        v = 0.5 * (c[0::2] + c[1::2])                      # rows 2j, 2j+1 -> between them
        left = np.concatenate([v[:, :1], v[:, 1:-1:2]], axis=1) if w > 2 else v[:, :1]
        sub = 0.25 * left + 0.5 * v[:, 0::2] + 0.25 * v[:, 1::2]   # columns 2k-1, 2k, 2k+1 -> at 2k
        plane = _quantise(sub, 128.0, 224.0).reshape(-1)
        n = plane.size
        out[h:].reshape(-1)[i * n:(i + 1) * n] = plane
    return out
