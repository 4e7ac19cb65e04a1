"""Smooth sections of every trail: greedy ellipse/parabola fits (Sec. 4.1)."""

from __future__ import annotations

from typing import Annotated

from ..op import Checkpoint, Progress, node
from .kinds import Sections, Trails
from ..op import Range


@node()
def sections(trails: Trails, *, tolerance: Annotated[float, Range(0.05, 100)] = 1.0,
             min_speed: Annotated[float, Range(0, 1000)] = 0.5,
             min_frames: Annotated[int, Range(2, 10000)] = 3, progress: Progress,
             checkpoint: Checkpoint) -> Sections:
    """Sections end where no conic fits within `tolerance` px RMS or the speed drops below `min_speed` px/frame."""
    from ..cues.sections import segment_trails

    return segment_trails(trails, tolerance=tolerance, min_speed=min_speed, min_frames=min_frames,
                          progress=progress,
                          fanout=(lambda jobs: checkpoint.map(sections_part, jobs)) if getattr(checkpoint, "spread", False) else None)


def sections_part(job, trails: Trails):
    """Some trails' sections, found where ``checkpoint.map`` runs them (a worker)."""
    from ..cues.sections import sections_of

    return sections_of(trails, job)
