"""Sink op: a picture of the plate and the occlusion buffer on a few frames (like the paper's Fig. 9)."""

from __future__ import annotations

from typing import Annotated

from ..op import Frames, OutPath, Range, node
from .kinds import Occlusion


@node()
def occlusion_montage(frames: Frames, background: Frames, occlusion: Occlusion, *, path: OutPath = "occlusion.png",
                      count: Annotated[int, Range(1, 32)] = 4) -> dict:
    """`count` frames where something stood in front of a feature: the frame, its plate, and what was in
    front (blue) with the occlusion buffer (red), written to `path`."""
    from ..atomic import write_image
    from ..vision.occlusion_picture import occlusion_montage as montage, pick_frames

    times = pick_frames(occlusion, count)
    img = montage(frames, background, occlusion, times)
    write_image(path, img)
    return {"path": str(path), "frames": times, "width": int(img.shape[1]), "height": int(img.shape[0])}
