"""Feature tracking (Sec. 3.1) and occlusion evidence (Sec. 3.2) from the user's outlines."""

from __future__ import annotations

from fractions import Fraction
from typing import Any, Literal

from ..engine.node import File, Frames, Progress, node


@node()
def track(frames: Frames, camera, *, outlines: File | dict | None = None, names: list[str] | None = None,
          frame: int | None = None, shrink_wrap: bool = True, points: Literal["harris", "color"] = "harris",
          threshold: float = 0.5, progress: Progress) -> Any:
    """Per feature and frame an LCAT, contour, centroid, confidence and occluded flag, plus depth codes.

    `outlines`: a JSON file {"frame": F, "features": {NAME: [[x, y], ...]}}, a mask PNG (1..N ids; `names`,
    `frame`), or the same mapping inline; a `synthetic` source brings its own (frame 0) when omitted.
    `shrink_wrap` fits each polygon to the feature's edges first.
    """
    from ..vision.outlines import load_outlines
    from ..vision.pipeline import track_clip

    info = frames.info
    size = (int(info["width"]), int(info["height"]))
    if outlines is None:
        if not hasattr(frames, "scene"):
            raise ValueError("param 'outlines' is required: outline each feature in one frame "
                             "(a JSON file, a mask PNG or an inline mapping)")
        outlines = {"frame": 0, "features": {k: v.tolist() for k, v in frames.scene().outlines.items()}}
    out = load_outlines(outlines, names=names, frame=frame, image_size=size)
    if not 0 <= out.frame < len(frames):
        raise ValueError(f"the outlines are drawn on frame {out.frame}, outside the clip (0..{len(frames) - 1})")
    return track_clip(frames, camera.homographies, dict(out.features), out.frame,
                      fps=float(Fraction(info.get("fps") or "30/1")), shrink_wrap=shrink_wrap, points=points,
                      threshold=threshold, progress=progress)
