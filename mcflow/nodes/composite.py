"""Per-frame op: a cue layer composited over its frame."""

from __future__ import annotations

from typing import Any

from ..op import Frame, node


@node(per_frame=True)
def composite(t, frames: Frame, layer: Frame) -> Any:
    """The premultiplied RGBA cue layer over the RGB frame."""
    from ..render.composite import over

    if layer.shape[:2] != frames.shape[:2]:
        raise ValueError(f"layer is {layer.shape[1]}x{layer.shape[0]} but the frame is "
                         f"{frames.shape[1]}x{frames.shape[0]}")
    return over(layer, frames)
