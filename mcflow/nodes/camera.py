"""Camera motion compensation: a homography per frame to the reference frame (Sec. 3)."""

from __future__ import annotations

from typing import Annotated

from ..op import File, Frames, Progress, node
from .kinds import Camera
from ..op import Range


@node()
def camera(frames: Frames, *, reference: Annotated[int, Range(0, 99_999)] = 0, exclude: File | dict | None = None,
           max_corners: Annotated[int, Range(16, 20_000)] = 1000,
           ransac_px: Annotated[float, Range(0.05, 50)] = 1.0, progress: Progress) -> Camera:
    """Homographies frame -> reference frame (Harris + LK, RANSAC, Levenberg-Marquardt, chained).

    `exclude`: outlines (the `track` node's format) of moving features, kept out of the estimate.
    """
    from ..vision.camera import estimate_camera, outline_exclusion

    n = len(frames)
    if not 0 <= reference < n:
        raise ValueError(f"reference frame {reference} is outside the clip (0..{n - 1})")
    mask = None
    if exclude is not None:
        from ..vision.outlines import load_outlines

        size = (int(frames.info["width"]), int(frames.info["height"]))
        out = load_outlines(exclude, image_size=size, clip_frames=n)
        mask = outline_exclusion(dict(out.features), out.frame, size)
    return estimate_camera(frames, reference=reference, exclude=mask, progress=progress,
                           max_corners=max_corners, ransac_px=ransac_px)
