"""The background plate of every frame (Sec. 4.4): the tracked features removed."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Annotated, Any

from ..hashing import hash_struct
from ..op import Checkpoint, Frames, Progress, Range, node
from .kinds import Tracks


@lru_cache(maxsize=8)
def _patch(digest: str):
    from ..blobs import read_blob
    from ..vision.plate import decode_patch

    return decode_patch(read_blob(digest))


@dataclass(frozen=True)
class PlateClip(Frames):
    """The source's frames with each frame's feature regions filled: only the holes are kept, one
    blob per frame in the store (``patches``: their digests), the rest is read from ``source``."""

    source: Any          # the input frames value (a video, a synthetic scene, stored frames)
    patches: tuple       # per frame: the digest of its mcflow.vision.plate.Patch blob
    sizes: tuple         # per frame: that blob's size in bytes
    margin: int = 0      # px each feature's region was grown by (a cell carries that much round it)

    @property
    def info(self) -> dict:
        return self.source.info

    def __len__(self) -> int:
        return len(self.patches)

    def frame_hash(self, t: int) -> str:
        return hash_struct(["mcflow.PlateFrame/2", self.source.frame_hash(t), self.patches[t]])

    def patch(self, t: int):
        """Frame ``t``'s :class:`mcflow.vision.plate.Patch` (its hole's box, mask and pixels)."""
        return _patch(self.patches[t])

    def get(self, t: int):
        from ..vision.plate import apply_patch

        return apply_patch(self.source.get(t), self.patch(t))

    def __mcflow_refs__(self):
        mine = list(zip(self.patches, self.sizes))
        return (self.source.__mcflow_refs__() if hasattr(self.source, "__mcflow_refs__") else []) + mine


@node()
def background(frames: Frames, track: Tracks, *, margin: Annotated[int, Range(0, 64)] = 6,
               reach: Annotated[int, Range(1, 100_000)] = 60, progress: Progress,
               checkpoint: Checkpoint) -> Frames:
    """Each frame with its tracked features removed, filled from frames t+-1, t+-2, ... (within `reach`)
    warped by the camera; `margin` px grown round each feature; what no frame shows is inpainted."""
    from ..log import warn
    from ..vision.plate import encode_patch, feature_mask, fill_plates

    n = len(frames)
    size = (int(frames.info["width"]), int(frames.info["height"]))
    masks = lru_cache(maxsize=2)(lambda k: feature_mask(track, k, size))
    digests: list = [None] * n
    sizes: list = [0] * n
    hole = unseen = 0
    bar = progress(2 * n)   # two sweeps over the clip
    try:
        for t, patch in fill_plates(frames.get, n, track.homographies, masks, margin=margin, reach=reach,
                                    progress=bar.update):
            data = encode_patch(patch)
            digests[t], sizes[t] = checkpoint.put_blob(data), len(data)
            hole += int(patch.mask.sum())
            unseen += patch.inpainted
    finally:
        bar.close()
    if unseen:
        warn(f"background: {100.0 * unseen / max(hole, 1):.1f} % of the feature regions no other frame "
             f"showed within {reach} frames; they were inpainted")
    return PlateClip(source=frames, patches=tuple(digests), sizes=tuple(sizes), margin=int(margin))
