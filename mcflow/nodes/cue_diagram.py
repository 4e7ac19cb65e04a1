"""Sink op: a picture of the trails, smooth sections and chosen sections (like Fig. 5)."""

from __future__ import annotations

from ..op import Frames, OutPath, node
from .kinds import Sections, Selection, Tracks, Trails


@node()
def cue_diagram(frames: Frames, trails: Trails, sections: Sections, select: Selection, track: Tracks, *, path: OutPath = "sections.png") -> dict:
    """Trails, smooth sections and the H-filter's choice side by side over the camera reference frame."""
    import numpy as np

    from ..atomic import write_image
    from ..cues.diagram import draw_sections

    hom = np.asarray(track.homographies, np.float64)
    ref = int(np.argmin([np.abs(h - np.eye(3)).sum() for h in hom]))  # the frame the camera maps to itself
    img = draw_sections(frames.get(ref), trails, sections, select)
    write_image(path, img)
    return {"path": str(path), "width": int(img.shape[1]), "height": int(img.shape[0]), "reference": ref}
