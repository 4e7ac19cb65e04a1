"""Source op: a procedurally generated clip with exact ground truth (``mcflow.synth``)."""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache
from typing import Annotated, Any, Literal

from ..hashing import hash_struct
from ..op import Code, Frames, Range, node
from .kinds import SynthFrames


@lru_cache(maxsize=4)
def _scene(params: tuple):
    """The scene for sorted (name, value) params, built once per process (its world texture is costly)."""
    from ..synth import make_scene

    kw = dict(params)
    return make_scene(kw.pop("kind"), **kw)


@dataclass(frozen=True)
class SynthClip(Frames):
    """A synthetic clip: regenerated frame by frame from its params (never stored whole)."""

    params: dict[str, Any]
    info: dict[str, Any]
    code: str = ""  # the op's code identity (mcflow.synth included): new scene code -> new frame hashes

    def scene(self):
        return _scene(tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in self.params.items())))

    def __len__(self) -> int:
        return int(self.info["frames"])

    def frame_hash(self, t: int) -> str:
        return hash_struct(["mcflow.SynthFrame/1", self.code, self.params, t])

    def get(self, t: int):
        return self.scene().frame(t)


@node()
def synthetic(*, scene: Literal["bounce", "pendulum", "crossing", "twins", "grow", "exit", "parts"] = "bounce",
              width: Annotated[int, Range(32, 4096)] = 640, height: Annotated[int, Range(32, 4096)] = 360,
              frames: Annotated[int, Range(1, 100_000)] = 90, fps: Annotated[float, Range(0.1, 1000)] = 30.0,
              seed: Annotated[int, Range(0, 2**31 - 1)] = 0, camera: Literal["static", "pan", "panzoom"] = "static",
              lighting: Annotated[float, Range(-0.99, 0.99)] = 0.0,
              noise: Annotated[float, Range(0, 100)] = 0.0, post: bool = False, code: Code) -> SynthFrames:
    """A synthetic scene with ground truth (bounce, pendulum, crossing; and, hard to track: twins, look-alikes
    that cross; grow, a box growing threefold as it turns; exit, a ball leaving the frame and coming back;
    parts, a hand swinging on a turning body, outlined as a part of it);
    `post` adds a static post in front."""
    if width < 16 or height < 16 or frames < 1:
        raise ValueError(f"scene size {width}x{height}, {frames} frames is too small (need >= 16x16, >= 1 frame)")
    params = {"kind": scene, "width": width, "height": height, "frames": frames, "fps": fps, "seed": seed,
              "camera": camera, "lighting": lighting, "noise": noise}
    if post:
        from ..synth.post import post_geometry

        # the post's seeded place, recorded so the scene is rebuilt from its params alone
        params["post"] = tuple(post_geometry(True, width, height, seed))
    rate = Fraction(fps).limit_denominator(1001)
    info = {"width": width, "height": height, "frames": frames, "fps": f"{rate.numerator}/{rate.denominator}",
            "time_base": f"{rate.denominator}/{rate.numerator}", "audio": None}
    return SynthClip(params=params, info=info, code=code)
