"""Per-frame op: the cue layer composited over its frame, or the frame rebuilt from cells (Sec. 4.4)."""

from __future__ import annotations

from typing import Any, Literal

from ..op import Frame, Frames, node
from .kinds import DepthCodes, Occlusion, Tracks


@node(per_frame=True)
def composite(t, frames: Frame, layer: Frame, background: Frames = None, track: Tracks = None,
              depth: DepthCodes = None, occlusion: Occlusion = None, *,
              mode: Literal["over", "cells"] = "over") -> Any:
    """`over`: the premultiplied RGBA cue layer over the frame. `cells`: the frame rebuilt as the paper
    does: its `background` plate, each tracked feature cut out as a cell and put back furthest first
    (`depth`), the cue layer, then what stood in front of the features (`occlusion`) on top."""
    from ..render.composite import over

    if layer.shape[:2] != frames.shape[:2]:
        raise ValueError(f"layer is {layer.shape[1]}x{layer.shape[0]} but the frame is "
                         f"{frames.shape[1]}x{frames.shape[0]}")
    if mode == "over":
        return over(layer, frames)
    if background is None or track is None:
        raise ValueError("composite mode 'cells' needs the background plate and the tracks: wire its "
                         "'background' and 'track' inputs (or use mode: over)")
    from ..render.cells import composite_cells, cut_cells

    plate = background.get(t)
    if plate.shape != frames.shape:
        raise ValueError(f"the background is {plate.shape[1]}x{plate.shape[0]} but the frame is "
                         f"{frames.shape[1]}x{frames.shape[0]}")
    cells = cut_cells(frames, track, t, depth=depth, occlusion=occlusion, margin=getattr(background, "margin", 0))
    return composite_cells(plate, cells, layer, frames)
