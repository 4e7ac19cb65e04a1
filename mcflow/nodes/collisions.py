"""Analysis op: where each feature collides (paper Sec. 4.2, Fig. 6), for the deformation cues."""

from __future__ import annotations

from typing import Annotated

from ..op import Range, node
from .kinds import Collisions, Tracks


@node()
def collisions(track: Tracks, *, min_turn: Annotated[float, Range(0, 2)] = 0.25) -> Collisions:
    """Where each feature's centroid path cannot be predicted by a second-order (Kalman) motion
    model: bounces, not a pendulum's turn. Per collision the sub-frame instant, the centroid, the
    plane's normal (bisecting incidence and reflection) and the impact parameter; a velocity jump
    the path's noise explains, or of less than `min_turn` of the speed, is not one."""
    from ..vision.collisions import collision_set

    return collision_set(track, min_turn=min_turn)
