"""Sink ops: frames to a video file or PNG folder, cue layers to RGBA files."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path
from typing import Annotated

from ..op import Frames, OutPath, Progress, node
from ..op import Range


def _rate(info: dict) -> tuple[Fraction, Fraction | None]:
    fps = Fraction(info.get("fps") or "30/1")
    tb = Fraction(info["time_base"]) if info.get("time_base") else None
    return fps, tb


@node()
def write_video(frames: Frames, *, path: OutPath = "out.mp4", crf: Annotated[int, Range(0, 51)] = 18,
                audio: bool = True, progress: Progress) -> dict:
    """Frames to an H.264 video (.mp4/.mov/.mkv) or a PNG folder (no suffix), keeping fps and audio."""
    from ..io import PngSequenceWriter, VideoWriter

    info = dict(frames.info)
    n = len(frames)
    if n == 0:
        raise ValueError("no frames to write")
    first = frames.get(0)
    h, w = first.shape[:2]
    fps, tb = _rate(info)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.suffix:
        writer = VideoWriter(out, w, h, fps, time_base=tb, crf=crf,
                             audio_from=info.get("audio") if audio else None)
    else:
        writer = PngSequenceWriter(out, fps=fps)
    with writer, progress(n) as bar:
        for t in range(n):
            writer.write(first if t == 0 else frames.get(t))
            bar.update(1)
    return {"path": str(out), "frames": n, "width": w, "height": h}


@node()
def write_layer(layer: Frames, *, path: OutPath = "cues.mov", codec: str = "prores_ks",
                progress: Progress) -> dict:
    """Premultiplied RGBA cue layers to a .mov with alpha (ProRes 4444 or qtrle) or a PNG folder."""
    from ..io import LayerWriter

    info = dict(layer.info)
    n = len(layer)
    first = layer.get(0)
    h, w = first.shape[:2]
    fps, tb = _rate(info)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with LayerWriter(Path(path), w, h, fps, time_base=tb, codec=codec) as writer, progress(n) as bar:
        for t in range(n):
            writer.write(first if t == 0 else layer.get(t))
            bar.update(1)
    return {"path": str(path), "frames": n, "width": w, "height": h}
