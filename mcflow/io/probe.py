"""What a video container says about itself, for :class:`~mcflow.io.video.VideoReader` to check.

Orientation
    A display matrix (MP4/MOV ``tkhd``; phones write one instead of turning the pixels) maps a
    decoded pixel ``(x, y)`` to where it is shown::

        x' = a x + c y + tx,    y' = b x + d y + ty

    with ``(a, b, c, d)`` stored as 16.16 fixed point in elements 0, 1, 3 and 4 of the 3x3 matrix.
    Quarter turns and mirrors are the eight signed permutations of ``[[a, c], [b, d]]``; any
    other matrix (a 30 degree turn, a shear) is refused rather than shown wrongly.

Declared length
    MP4/MOV give the exact sample count (``nb_frames``); Matroska and others give a duration
    (the stream's ``DURATION`` tag, or the container's when the video is its only stream), from
    which the frame count is known to about one frame.

Layout of an unreadable MP4
    A file whose top-level boxes (``ftyp``, ``mdat``, ...) are there but whose index (``moov``)
    is not was cut short while its index was still to be written at the end.
"""
from __future__ import annotations

import os
import re
import struct
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import av
import numpy as np

__all__ = ["Orientation", "orientation_of", "declared_frames", "mp4_diagnosis", "frame_steps",
           "MAX_SIDE", "MAX_PIXELS"]

# Larger than any real camera or cinema format (12K is 12288 x 6480 = 80 Mpx): a declared size
# beyond these is damage, and decoding it would only exhaust memory.
MAX_SIDE = 32768
MAX_PIXELS = 1 << 27

_NAMES = {(1, 0, 0, 1): "upright",
          (0, 1, -1, 0): "rotated 90° clockwise",
          (0, -1, 1, 0): "rotated 90° counterclockwise",
          (-1, 0, 0, -1): "rotated 180°",
          (-1, 0, 0, 1): "mirrored left-right",
          (1, 0, 0, -1): "flipped upside down",
          (0, 1, 1, 0): "rotated 90° clockwise and mirrored left-right",
          (0, -1, -1, 0): "rotated 90° clockwise and flipped upside down"}


@dataclass(frozen=True)
class Orientation:
    """A quarter turn and/or mirror, as the signed permutation ``(a, b, c, d)`` (see module doc)."""

    a: int = 1
    b: int = 0
    c: int = 0
    d: int = 1

    @property
    def upright(self) -> bool:
        return (self.a, self.b, self.c, self.d) == (1, 0, 0, 1)

    @property
    def swaps(self) -> bool:
        """Width and height trade places (a 90 or 270 degree turn)."""
        return self.a == 0

    def describe(self) -> str:
        return _NAMES[(self.a, self.b, self.c, self.d)]

    def apply(self, img: np.ndarray) -> np.ndarray:
        """The (H, W, C) image as shown: ``D[y', x'] = S[y, x]``; a contiguous copy unless upright."""
        if self.upright:
            return img
        if self.swaps:   # x' = c y, y' = b x: rows of D run along x of S
            out = img.transpose(1, 0, 2)
            flip_rows, flip_cols = self.b < 0, self.c < 0
        else:            # x' = a x, y' = d y
            out = img
            flip_rows, flip_cols = self.d < 0, self.a < 0
        if flip_rows:
            out = out[::-1]
        if flip_cols:
            out = out[:, ::-1]
        return np.ascontiguousarray(out)


def _quarter(v: float, scale: float) -> int | None:
    for q in (-1, 0, 1):
        if abs(v - q * scale) <= 0.01 * scale:
            return q
    return None


def orientation_of(frame: av.VideoFrame, where: Path) -> Orientation:
    """The orientation asked by ``frame``'s display matrix (upright without one).

    Raises ValueError for a matrix that is not a quarter turn or mirror.
    """
    from av.sidedata.sidedata import Type

    sd = frame.side_data.get(Type.DISPLAYMATRIX)
    if sd is None:
        return Orientation()
    m = np.frombuffer(bytes(sd), np.int32)
    if m.size != 9:
        return Orientation()
    a, b, c, d = (float(m[i]) / 65536.0 for i in (0, 1, 3, 4))
    scale = max(abs(a), abs(b), abs(c), abs(d))
    qs = [_quarter(v, scale) for v in (a, b, c, d)] if scale > 0 else [None]
    key = tuple(qs)
    if key not in _NAMES:
        # x' = a x + c y, y' = b x + d y with y down: the x axis turns clockwise by atan2(b, a).
        turn = f"a {np.degrees(np.arctan2(b, a)) % 360:.0f}° clockwise turn" if scale > 0 else "an empty picture"
        raise ValueError(f"{where}: its display matrix asks for {turn} (or a shear); mcflow turns "
                         f"frames by quarter turns only: re-encode it upright "
                         f"(e.g. ffmpeg -i {where.name} upright.mp4)")
    return Orientation(*key)


_DURATION_TAG = re.compile(r"^(\d+):(\d{2}):(\d{2}(?:\.\d+)?)$")


def declared_frames(container, stream, fps: Fraction) -> tuple[int, bool] | None:
    """(frame count the container declares, whether it is exact) or None if it declares nothing."""
    if stream.frames and stream.frames > 0:
        return int(stream.frames), True
    seconds = None
    if stream.duration is not None and stream.duration > 0:
        seconds = float(stream.duration * stream.time_base)
    else:
        tag = {k.lower(): v for k, v in stream.metadata.items()}.get("duration", "")
        m = _DURATION_TAG.match(tag.strip())
        if m:
            seconds = int(m.group(1)) * 3600 + int(m.group(2)) * 60 + float(m.group(3))
        elif len(container.streams) == 1 and container.duration:
            seconds = container.duration / 1_000_000
    if not seconds or not fps:
        return None
    return round(seconds * float(fps)), False


def mp4_diagnosis(path: Path) -> str | None:
    """Why an ISO-BMFF (MP4/MOV) file cannot be opened, from its top-level boxes; None if unknown."""
    try:
        size = os.path.getsize(path)
        with open(path, "rb") as f:
            types, pos = [], 0
            while pos + 8 <= size and len(types) < 10000:
                f.seek(pos)
                n, kind = struct.unpack(">I4s", f.read(8))
                if n == 1:
                    n = struct.unpack(">Q", f.read(8))[0]
                elif n == 0:
                    n = size - pos
                if n < 8 or not re.fullmatch(rb"[A-Za-z0-9 ]{4}", kind):
                    break
                types.append(kind.decode("ascii"))
                pos += n
    except OSError:
        return None
    if not types or types[0] not in ("ftyp", "moov", "mdat", "free", "skip", "wide", "styp"):
        return None
    if "moov" not in types:
        return ("it has no index (no 'moov' box): the file was cut short before its writer finished, "
                "and it cannot be read; copy or export it again")
    if pos > size:
        return "it is cut short (its last box runs past the end of the file)"
    return None


def frame_steps(pts: list[int], time_base: Fraction, fps: Fraction) -> tuple[float, float] | None:
    """(shortest, longest) step between frames in seconds if they vary beyond timestamp rounding."""
    if len(pts) < 3 or not fps:
        return None
    steps = np.diff(np.asarray(pts, np.int64))
    nominal = float(1 / (fps * time_base))   # ticks per frame
    # A coarse time base (Matroska's milliseconds) rounds each pts by up to half a tick.
    tolerance = max(1.0, 0.02 * nominal)
    if float(np.abs(steps - nominal).max()) <= tolerance:
        return None
    tb = float(time_base)
    return float(steps.min()) * tb, float(steps.max()) * tb
