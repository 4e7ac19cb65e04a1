"""Sink op: the camera-compensated clip on one canvas with each frame's viewport (Fig. 2, left)."""

from __future__ import annotations

from ..engine.node import Frames, OutPath, node


@node()
def camera_montage(frames: Frames, camera, *, path: OutPath = "camera.png", every: int = 10) -> dict:
    """Every `every`-th frame warped into the reference frame, viewports outlined, written to `path`."""
    import cv2

    from ..vision.camera import viewport_montage

    if every < 1:
        raise ValueError(f"every must be >= 1, got {every}")
    img = viewport_montage(frames, camera.homographies, every=every)
    if not cv2.imwrite(str(path), cv2.cvtColor(img, cv2.COLOR_RGB2BGR)):
        raise OSError(f"cannot write {path}")
    return {"path": str(path), "width": int(img.shape[1]), "height": int(img.shape[0])}
