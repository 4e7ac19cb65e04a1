"""Analysis op: the occluding pixels in front of each feature and the occlusion buffer (Sec. 4.3)."""

from __future__ import annotations

from typing import Annotated

from ..op import Frames, Progress, Range, node
from .kinds import Occlusion, Tracks


@node()
def occlusion(frames: Frames, track: Tracks, background: Frames, *,
              tolerance: Annotated[float, Range(1, 255)] = 20.0, band: Annotated[int, Range(0, 64)] = 1,
              progress: Progress) -> Occlusion:
    """Where the static world stands in front of each feature (like its `background` plate inside the
    feature, `band` px or more in from its edge, grown over the same colour), remembered with its
    colour until the colour changes by more than `tolerance` levels: the cues are hidden there."""
    from ..vision.occlusion_buffer import occlusion_set

    if len(background) != len(frames):
        raise ValueError(f"background has {len(background)} frames but the clip has {len(frames)}")
    return occlusion_set(frames, background, track, tolerance=tolerance, band=band, progress=progress)
