"""Per-frame op: the augmentation cue layer (premultiplied RGBA) of frame ``t`` (paper Sec. 4.1).

Streak lines are swept along the sections the H-filter chose, ghosting lines trace the trailing
edge at earlier frames along them, futurist echoes the whole outline. The cues of a feature sit
behind that feature and behind every feature at least as near as it (depth codes of the occlusion
graph, Sec. 3.2 and 4.4): they are hidden inside those features' contours at frame ``t``. Where the
style's ``deform`` deforms the features (Sec. 4.2), each feature's cues are deformed with it on a
warp mesh, and hidden inside the deformed outlines: the layer fits the deformed frame the cell
compositor makes from the same tracks, `collisions` and style.
"""

from __future__ import annotations

from typing import Annotated, Any

from ..op import FrameSize, Style, node
from .kinds import Collisions, DepthCodes, Occlusion, Selection, Tracks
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

    return [f for name in ("disc", "line", "warp_mesh") for f in program_files(name)]


def _deformations(track, collisions, t: int, section) -> dict:
    """Each feature's deformation at frame ``t`` as the style's ``deform`` section says (frame
    pixels -> frame pixels, None where nothing moves); empty for mode ``none``."""
    from ..cues.deform import frame_mapping, motions_of
    from ..cues.options import DeformStyle

    deform = DeformStyle.from_section(section)
    if deform.mode == "none":
        return {}
    motions = motions_of(track, collisions)
    hom = track.homographies[min(int(t), track.frames - 1)]
    return {name: frame_mapping(ft, hom, t, motions[name], deform)
            for name, ft in track.features.items() if t < len(ft)}


@node(per_frame=True, style={"streak": {}, "ghost": {}, "echo": {}, "deform": {}}, gl=True, files=_shader_files)
def render(t, frames: FrameSize, select: Selection, track: Tracks, depth: DepthCodes, occlusion: Occlusion = None,
           collisions: Collisions = None, *,
           opacity: Annotated[float, Range(0, 1)] = 1.0,
           style: Style) -> Any:
    """Streak lines, ghosting lines and echoes of frame t as a premultiplied RGBA layer; `opacity` scales all;
    with an `occlusion` input each feature's cues pass behind what its occlusion buffer holds; where the
    style's `deform` deforms the features, their cues are deformed with them (wire the `collisions`
    the compositor is given)."""
    from ..cues.frame import frame_cues
    from ..cues.options import CueStyle
    from ..render.cues import draw_cues

    h, w = frames
    maps = _deformations(track, collisions, t, style["deform"])
    mesh = None
    if any(m is not None for m in maps.values()):
        from ..render.warp import shared_mesh

        mesh = shared_mesh(w, h)
    return draw_cues(_layer(w, h), frame_cues(select, track, t, CueStyle.from_style(style), opacity, depth=depth,
                                                occlusion=occlusion, deform=maps), mesh)
