"""Source op: a clip of one solid colour (a plate for cue layers, and a cheap test source)."""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Annotated, Any

from ..hashing import hash_struct
from ..op import Frames, Range, node


@dataclass(frozen=True)
class SolidClip(Frames):
    """``frames`` frames of ``width`` x ``height`` RGB pixels, all ``color``."""

    color: tuple[int, int, int]
    info: dict[str, Any]

    def __len__(self) -> int:
        return int(self.info["frames"])

    def frame_hash(self, t: int) -> str:
        return hash_struct(["mcflow.SolidFrame/1", list(self.color), self.info["width"], self.info["height"]])

    def get(self, t: int):
        import numpy as np

        if not 0 <= t < len(self):
            raise IndexError(f"frame {t} out of range 0..{len(self) - 1}")
        frame = np.empty((self.info["height"], self.info["width"], 3), np.uint8)
        frame[:] = self.color
        return frame


@node()
def solid(*, width: Annotated[int, Range(1, 16_384)] = 64, height: Annotated[int, Range(1, 16_384)] = 64,
          frames: Annotated[int, Range(1, 100_000)] = 10, fps: Annotated[float, Range(0.1, 1000)] = 24.0,
          color: list[Annotated[int, Range(0, 255)]] = [0, 0, 0]) -> Frames:  # noqa: B006 - read-only default
    """A clip of one solid RGB colour (0..255)."""
    if width < 1 or height < 1 or frames < 1:
        raise ValueError(f"a solid clip needs a positive size and frame count, got {width}x{height}x{frames}")
    if len(color) != 3 or not all(0 <= c <= 255 for c in color):
        raise ValueError(f"color must be three values 0..255, got {color}")
    rate = Fraction(fps).limit_denominator(1001)
    info = {"width": width, "height": height, "frames": frames, "fps": f"{rate.numerator}/{rate.denominator}",
            "time_base": f"{rate.denominator}/{rate.numerator}", "audio": None}
    return SolidClip(color=tuple(int(c) for c in color), info=info)
