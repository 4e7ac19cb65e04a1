"""Per-frame op: the cue layer composited over its frame, or the frame rebuilt from cells (Sec. 4.4),
each feature's cell deformed on a warp mesh (Sec. 4.2) where the style's `deform` asks for it."""

from __future__ import annotations

from typing import Any, Literal

from ..op import Frame, Frames, Style, node
from .kinds import Collisions, DepthCodes, Occlusion, Tracks


def _with_edges(mask):
    """``mask`` grown by an occluder's anti-aliased edge and the comparison blur's reach (as the
    occlusion buffer hides cues: :meth:`mcflow.vision.occlusion_buffer.OcclusionSet.hidden`)."""
    import cv2
    import numpy as np

    from ..vision.occluders import BLUR

    r = 1 + int(np.ceil(BLUR))
    return cv2.dilate(mask.astype(np.uint8), cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))) > 0


def _shader_files() -> list:
    from ..render.programs import program_files

    return program_files("warp_mesh")


@node(per_frame=True, style={"deform": {}, "smear": {}}, gl=True, files=_shader_files)
def composite(t, frames: Frame, layer: Frame, background: Frames = None, track: Tracks = None,
              depth: DepthCodes = None, occlusion: Occlusion = None, collisions: Collisions = None, *,
              mode: Literal["over", "cells"] = "over", style: Style) -> Any:
    """`over`: the premultiplied RGBA cue layer over the frame. `cells`: the frame rebuilt as the paper
    does: its `background` plate, each tracked feature cut out as a cell and put back furthest first
    (`depth`), deformed as the style's `deform` says (squash and stretch, squashing against the plane
    at the `collisions`; drag; inertia), the cue layer, then what stood in front of the features
    (`occlusion`) on top, never warped; with the style's `smear`, each cell is its own motion blur
    instead (averaged along its recent path)."""
    from ..cues.options import DeformStyle, SmearStyle
    from ..render.composite import over

    if layer.shape[:2] != frames.shape[:2]:
        raise ValueError(f"layer is {layer.shape[1]}x{layer.shape[0]} but the frame is "
                         f"{frames.shape[1]}x{frames.shape[0]}")
    deform = DeformStyle.from_section(style["deform"])
    smear = SmearStyle.from_section(style["smear"])
    if smear.enabled and deform.mode != "none" and t == 0:
        from ..log import warn

        warn(f"composite: smear is not drawn on a deformed feature (deform mode {deform.mode!r}): set one of them")
    smear_on = smear.enabled and deform.mode == "none"
    if mode == "over":
        if deform.mode != "none" and t == 0:
            from ..log import warn

            warn(f"composite: deform mode {deform.mode!r} needs the cell compositor (mode: cells, with the "
                 "background and track wired); mode 'over' draws no deformation")
        return over(layer, frames)
    if background is None or track is None:
        raise ValueError("composite mode 'cells' needs the background plate and the tracks: wire its "
                         "'background' and 'track' inputs (or use mode: over)")
    from ..render.cells import composite_cells, cut_cells

    plate = background.get(t)
    if plate.shape != frames.shape:
        raise ValueError(f"the background is {plate.shape[1]}x{plate.shape[0]} but the frame is "
                         f"{frames.shape[1]}x{frames.shape[0]}")
    # a deformed or smeared cell carries what stands in front of it as a hole, so there the occluding pixels
    # must be the static world's (undeformed, a wrong one is pasted back where it was: no change)
    moves = deform.mode != "none" or smear_on
    cells = cut_cells(frames, track, t, depth=depth, occlusion=occlusion, margin=getattr(background, "margin", 0),
                      plate=plate if moves else None)
    warp = in_front = None
    h, w = frames.shape[:2]
    if smear_on:
        def warp(cell):
            from ..render.cells import smeared

            ft = track.features[cell.feature]
            return smeared(cell, ft, t, ft.contour(t, cell.to_reference), smear.frames, smear.samples, (w, h))
    elif deform.mode != "none":
        from ..cues.deform import frame_mapping, motions_of
        from ..render.warp import shared_mesh

        mesh, motions = shared_mesh(w, h), motions_of(track, collisions)

        def warp(cell):
            from ..render.cells import deformed

            ft = track.features[cell.feature]
            moved = frame_mapping(ft, cell.to_reference, t, motions[cell.feature], deform)
            return deformed(cell, ft.contour(t, cell.to_reference), moved, mesh)
    if moves and occlusion is not None:
        def in_front(cell, covered):
            """The occlusion buffer, followed on by colour where the warped cell now reaches or
            its own cell did, over what never moved, where the frame shows the static world (a
            wrong template on the feature's own blur would paste the undeformed feature back),
            with the occluders' own edges."""
            from ..render.cells import FRONT_TOLERANCE
            from ..vision.occluders import colour_distance, extend

            held = occlusion.buffer.get(cell.feature)
            if held is None or t >= len(held) or held[t].empty:
                return None
            mask = held[t].full((w, h))
            # followed on only over what nothing was ever seen to cross (a frame pixel near the
            # plate where a feature passed is the faint fringe of its blur, not an occluder)
            more = extend(mask, frames, plate, covered, seen=occlusion.ever_moved(t, track.homographies))
            core = (mask | more) & (colour_distance(frames, plate) <= FRONT_TOLERANCE)
            return _with_edges(core) & covered

    return composite_cells(plate, cells, layer, frames, warp=warp, in_front=in_front)
