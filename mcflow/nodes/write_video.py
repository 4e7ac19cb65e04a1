"""Sink ops: frames to a video file or PNG folder, cue layers to RGBA files."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path
from typing import Annotated, Literal

from ..op import Frames, OutPath, Progress, node
from ..op import Range


def _rate(info: dict) -> tuple[Fraction, Fraction | None]:
    fps = Fraction(info.get("fps") or "30/1")
    tb = Fraction(info["time_base"]) if info.get("time_base") else None
    return fps, tb


PRESETS = ("ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow", "slower", "veryslow")


@node()
def write_video(frames: Frames, *, path: OutPath = "out.mp4", crf: Annotated[int, Range(0, 51)] = 18,
                preset: Literal[PRESETS] = "medium", scale: Annotated[float, Range(0.1, 1.0)] = 1.0,
                audio: bool = True, progress: Progress) -> dict:
    """Frames to an H.264 video (.mp4/.mov/.mkv) or a PNG folder (no suffix), keeping fps and audio.

    `crf` and `preset` are libx264's quality and speed (18 and medium: final output); `scale` shrinks
    the picture (even sizes for H.264), as `mcflow run --preview` does for a quick look.
    """
    import cv2

    from ..io import PngSequenceWriter, VideoWriter

    info = dict(frames.info)
    n = len(frames)
    if n == 0:
        raise ValueError("no frames to write")
    first = frames.get(0)
    h0, w0 = first.shape[:2]
    w, h = (w0, h0) if scale == 1.0 else (max(2, 2 * round(w0 * scale / 2)), max(2, 2 * round(h0 * scale / 2)))

    def sized(img):
        return img if (w, h) == (w0, h0) else cv2.resize(img, (w, h), interpolation=cv2.INTER_AREA)

    fps, tb = _rate(info)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.suffix:
        writer = VideoWriter(out, w, h, fps, time_base=tb, crf=crf, preset=preset,
                             audio_from=info.get("audio") if audio else None)
    else:
        writer = PngSequenceWriter(out, fps=fps)
    with writer, progress(n) as bar:
        for t in range(n):
            writer.write(sized(first if t == 0 else frames.get(t)))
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
