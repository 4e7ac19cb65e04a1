"""Sink op: the camera-compensated clip on one canvas with each frame's viewport (Fig. 2, left)."""

from __future__ import annotations

from typing import Annotated

from ..op import Frames, OutPath, node
from .kinds import Camera
from ..op import Range


@node()
def camera_montage(frames: Frames, camera: Camera, *, path: OutPath = "camera.png",
                   every: Annotated[int, Range(1, 100_000)] = 10) -> dict:
    """Every `every`-th frame warped into the reference frame, viewports outlined, written to `path`."""

    from ..atomic import write_image
    from ..vision.camera import viewport_montage

    if every < 1:
        raise ValueError(f"every must be >= 1, got {every}")
    img = viewport_montage(frames, camera.homographies, every=every)
    write_image(path, img)
    return {"path": str(path), "width": int(img.shape[1]), "height": int(img.shape[0])}
