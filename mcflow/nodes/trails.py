"""Correspondence trails over each feature's trailing edge (Sec. 4.1)."""

from __future__ import annotations

from typing import Annotated

from ..op import node
from .kinds import Tracks, Trails
from ..op import Range


@node()
def trails(track: Tracks, *, spacing: Annotated[float, Range(0.5, 50)] = 4.0,
           min_speed: Annotated[float, Range(0, 1000)] = 0.5,
           min_length: Annotated[int, Range(2, 10000)] = 3) -> Trails:
    """Trailing-edge samples every `spacing` px linked frame to frame; trails shorter than `min_length` dropped."""
    from ..cues.trails import clip_trails
    return clip_trails(track, spacing=spacing, min_speed=min_speed, min_length=min_length)
