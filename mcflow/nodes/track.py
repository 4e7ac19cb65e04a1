"""Feature tracking (Sec. 3.1) and occlusion evidence (Sec. 3.2) from the user's outlines."""

from __future__ import annotations

from fractions import Fraction
from typing import Annotated, Literal

from ..op import Checkpoint, File, Frames, Progress, node
from .kinds import Camera, Tracks
from ..op import Range


@node()
def track(frames: Frames, camera: Camera, *, outlines: File | dict | None = None, names: list[str] | None = None,
          frame: Annotated[int, Range(0, 99_999)] | None = None, shrink_wrap: bool = True,
          points: Literal["harris", "color"] = "harris", threshold: Annotated[float, Range(0, 1)] = 0.5,
          parents: dict[str, str] | None = None, flow: bool = False, progress: Progress,
          checkpoint: Checkpoint) -> Tracks:
    """Per feature and frame an LCAT, contour, centroid, confidence and occluded flag, plus occlusion evidence.

    `outlines`: a JSON file {"frame": F, "features": {NAME: [[x, y], ...]}}, a mask PNG (1..N ids; `names`,
    `frame`), or the same mapping inline; a `synthetic` source brings its own (frame 0) when omitted.
    A part of an articulated subject is {"outline": [[x, y], ...], "parent": NAME} in the file, or named in
    `parents` ({part: parent}, the way for a mask): it is tracked after its parent and carried by it.
    `shrink_wrap` fits each polygon to the feature's edges first. `flow` also measures a feature that no
    longer matches its own look by the dense optical flow over its outline (turning, fast-growing or long
    partly hidden objects; it may ride an occluder of similar colours). Each finished feature is kept, so a
    run killed half-way resumes from there.
    """
    from ..vision.outlines import load_outlines
    from ..vision.pipeline import track_clip

    info = frames.info
    size = (int(info["width"]), int(info["height"]))
    if outlines is None:
        if not hasattr(frames, "scene"):
            raise ValueError("param 'outlines' is required: outline each feature in one frame "
                             "(a JSON file, a mask PNG or an inline mapping)")
        scene = frames.scene()
        outlines = {"frame": 0, "features": {k: v.tolist() for k, v in scene.outlines.items()}}
        parents = {**scene.parents, **(parents or {})}
    out = load_outlines(outlines, names=names, frame=frame, image_size=size, clip_frames=len(frames), parents=parents)
    return track_clip(frames, camera.homographies, dict(out.features), out.frame,
                      fps=float(Fraction(info.get("fps") or "30/1")), shrink_wrap=shrink_wrap, points=points,
                      threshold=threshold, progress=progress, checkpoint=checkpoint, parents=out.parents, flow=flow,
                      fanout=(lambda jobs: checkpoint.map(track_one, jobs)) if getattr(checkpoint, "spread", False) else None)


def track_one(job, frames: Frames, camera: Camera):
    """One feature of the clip, tracked where ``checkpoint.map`` runs it (a worker): the node's inputs
    come after the job."""
    from ..vision.pipeline import track_feature

    return track_feature(frames, camera.homographies, job)
