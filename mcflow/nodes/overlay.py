"""Per-frame op: tracking results drawn over the frame, for eyeballing."""

from __future__ import annotations

from typing import Any

from ..op import Frame, node


@node(per_frame=True)
def overlay(t, frames: Frame, track, depth) -> Any:
    """Contours, centroids, occlusion state and depth codes over frame t."""
    from ..depth.model import DepthOrder
    from ..vision.draw import draw_tracks

    if not isinstance(depth, DepthOrder):
        raise ValueError("overlay needs the output of a `depth` node as its `depth` input")
    return draw_tracks(frames, track, t, dict(depth.codes))
