"""Per-frame op: tracking results drawn over the frame, for eyeballing."""

from __future__ import annotations

from typing import Any

from ..op import Frame, node
from .kinds import DepthCodes, Tracks


@node(per_frame=True)
def overlay(t, frames: Frame, track: Tracks, depth: DepthCodes) -> Any:
    """Contours, centroids, occlusion state and depth codes over frame t."""
    from ..vision.track_overlay import draw_tracks

    return draw_tracks(frames, track, t, dict(depth.codes))
