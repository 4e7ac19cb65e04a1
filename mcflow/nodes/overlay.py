"""Per-frame op: tracking results drawn over the frame, for eyeballing."""

from __future__ import annotations

from typing import Any

from ..op import Frame, node


@node(per_frame=True)
def overlay(t, frames: Frame, track, depth=None) -> Any:
    """Contours, centroids, occlusion state and depth codes over frame t."""
    from ..vision.draw import draw_tracks

    codes = depth["depth"] if isinstance(depth, dict) else track.depth
    return draw_tracks(frames, track, t, codes or {})
