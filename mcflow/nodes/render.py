"""Per-frame op: the augmentation cue layer (premultiplied RGBA) of frame ``t`` (paper Sec. 4.1).

Streak lines are swept along the sections the H-filter chose, ghosting lines trace the trailing
edge at earlier frames along them, futurist echoes the whole outline. The cues of a feature sit
behind that feature and behind every feature at least as near as it (depth codes of the occlusion
graph, Sec. 3.2 and 4.4): they are hidden inside those features' contours at frame ``t``.
"""

from __future__ import annotations

from typing import Annotated, Any

from ..op import Frame, Style, node
from .kinds import DepthCodes, Occlusion, Selection, Tracks
from ..op import Range

_LAYERS: dict = {}


def _layer(width: int, height: int):
    """One cue layer per frame size, kept for the life of the process (one GL context)."""
    if (width, height) not in _LAYERS:
        from ..render.layer import CueLayer

        _LAYERS[(width, height)] = CueLayer(width, height)
    return _LAYERS[(width, height)]


def _shader_files() -> list:
    """The GL programs ``render`` draws with, and what they include: part of its code."""
    from ..render.programs import program_files

    return [f for name in ("disc", "line") for f in program_files(name)]


@node(per_frame=True, style={"streak": {}, "ghost": {}, "echo": {}}, gl=True, files=_shader_files)
def render(t, frames: Frame, select: Selection, track: Tracks, depth: DepthCodes, occlusion: Occlusion = None, *,
           opacity: Annotated[float, Range(0, 1)] = 1.0,
           style: Style) -> Any:
    """Streak lines, ghosting lines and echoes of frame t as a premultiplied RGBA layer; `opacity` scales all;
    with an `occlusion` input each feature's cues pass behind what its occlusion buffer holds."""
    from ..cues.frame import frame_cues
    from ..cues.options import CueStyle
    from ..render.cues import draw_cues

    h, w = frames.shape[:2]
    return draw_cues(_layer(w, h), frame_cues(select, track, t, CueStyle.from_style(style), opacity, depth=depth,
                                                occlusion=occlusion))
