"""Camera motion compensation: a homography per frame to the reference frame (Sec. 3)."""

from __future__ import annotations

from typing import Any

from ..engine.node import Frames, Progress, node


@node()
def camera(frames: Frames, *, reference: int = 0, max_corners: int = 1000, ransac_px: float = 1.0,
           progress: Progress) -> Any:
    """Homographies frame -> reference frame (Harris + LK, RANSAC, Levenberg-Marquardt, chained)."""
    from ..vision.camera import estimate_camera

    n = len(frames)
    if not 0 <= reference < n:
        raise ValueError(f"reference frame {reference} is outside the clip (0..{n - 1})")
    return estimate_camera(frames, reference=reference, progress=progress, max_corners=max_corners,
                           ransac_px=ransac_px)
