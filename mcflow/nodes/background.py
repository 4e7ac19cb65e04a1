"""The background plate of every frame (Sec. 4.4): the tracked features removed."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any

from ..hashing import hash_struct
from ..op import Frames, Progress, Range, node
from .kinds import Tracks


@dataclass(frozen=True)
class PlateClip(Frames):
    """The source's frames with each frame's feature regions filled: only the holes are kept
    (``patches``), the rest is read from ``source`` when a frame is asked for."""

    source: Any          # the input frames value (a video, a synthetic scene, stored frames)
    patches: tuple       # one mcflow.vision.plate.Patch per frame
    digests: tuple       # per frame: hash of its patch (with the source frame's hash: the frame hash)
    margin: int = 0      # px each feature's region was grown by (a cell carries that much round it)

    @property
    def info(self) -> dict:
        return self.source.info

    def __len__(self) -> int:
        return len(self.patches)

    def frame_hash(self, t: int) -> str:
        return hash_struct(["mcflow.PlateFrame/1", self.source.frame_hash(t), self.digests[t]])

    def get(self, t: int):
        from ..vision.plate import apply_patch

        return apply_patch(self.source.get(t), self.patches[t])

    def __mcflow_refs__(self):
        return self.source.__mcflow_refs__() if hasattr(self.source, "__mcflow_refs__") else []


@node()
def background(frames: Frames, track: Tracks, *, margin: Annotated[int, Range(0, 64)] = 6,
               reach: Annotated[int, Range(1, 100_000)] = 60, progress: Progress) -> Frames:
    """Each frame with its tracked features removed, filled from frames t+-1, t+-2, ... (within `reach`)
    warped by the camera; `margin` px grown round each feature; what no frame shows is inpainted."""
    from functools import lru_cache

    from ..log import warn
    from ..vision.plate import feature_mask, fill_plate, patch_of

    n = len(frames)
    size = (int(frames.info["width"]), int(frames.info["height"]))
    get = lru_cache(maxsize=2 * min(reach, 16) + 2)(frames.get)
    mask_at = lru_cache(maxsize=2 * min(reach, 16) + 2)(lambda k: feature_mask(track, k, size))
    patches, digests = [], []
    bar = progress(n)
    for t in range(n):
        patch = patch_of(fill_plate(t, get, track.homographies, mask_at, margin=margin, reach=reach))
        patches.append(patch)
        digests.append(hash_struct(["mcflow.Patch/1", patch.x0, patch.y0, patch.mask, patch.pixels]))
        bar.update(1)
    bar.close()
    hole = sum(int(p.mask.sum()) for p in patches)
    unseen = sum(p.inpainted for p in patches)
    if unseen:
        warn(f"background: {100.0 * unseen / max(hole, 1):.1f} % of the feature regions no other frame "
             f"showed within {reach} frames; they were inpainted")
    return PlateClip(source=frames, patches=tuple(patches), digests=tuple(digests), margin=int(margin))
