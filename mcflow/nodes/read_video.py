"""Source op: a video file or a folder of images, streamed with exact frame indexing."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any

from ..hashing import hash_file, hash_path, hash_struct
from ..op import Code, File, Frames, Range, node

_READERS: dict[tuple, Any] = {}


@dataclass(frozen=True)
class VideoClip(Frames):
    """A clip on disk, identified by its content; frames are decoded on demand.

    ``rate_from``: for an image folder whose frame rate came from a sidecar file (a ``meta.json``,
    mcflow's frame manifest), that file's path and content hash: part of what was read.
    ``code``: the op's code identity (the readers it imports included), so a change in how frames
    are decoded (colour, rotation) gives new frame hashes downstream.
    """

    path: str
    content: str
    info: dict[str, Any]
    fps: float | None = None
    allow_gaps: bool = False
    rate_from: dict[str, str] | None = None
    code: str = ""

    def _reader(self):
        k = (self.path, self.content, self.info["fps"], self.allow_gaps)
        if k not in _READERS:
            from fractions import Fraction
            from pathlib import Path

            from ..io import open_frames

            # The rate found when the clip was read, not the sidecars again; its warnings were said then.
            fps = Fraction(self.info["fps"]) if Path(self.path).is_dir() else None
            _READERS[k] = open_frames(self.path, fps=fps, allow_gaps=self.allow_gaps, quiet=True)
        return _READERS[k]

    def __len__(self) -> int:
        return int(self.info["frames"])

    def frame_hash(self, t: int) -> str:
        return hash_struct(["mcflow.VideoFrame/2", self.content, self.code, t])

    def get(self, t: int):
        return self._reader()[t]

    def size(self, t: int) -> tuple[int, int]:
        return int(self.info["height"]), int(self.info["width"])   # every frame's, checked as each decodes


@node()
def read_video(*, path: File, fps: Annotated[float, Range(0.1, 1000)] | None = None,
               allow_gaps: bool = False, code: Code) -> Frames:
    """A video file (mp4, mov, mkv, ...) or a folder of numbered PNG/JPG frames (rate: fps, or its meta.json)."""
    from pathlib import Path

    from ..budget import check_source
    from ..io import ImageSequenceReader, fps_sidecars, open_frames
    from ..reads import note_read

    if fps is None and Path(path).is_dir():
        for sidecar in fps_sidecars(Path(path)):   # where the rate may come from, present or not
            note_read(sidecar)
    with open_frames(path, fps=fps, allow_gaps=allow_gaps) as reader:
        info = reader.info.to_json()
        # A frame too large to allocate is refused before anything decodes it; a long clip is not:
        # its length is real work the user asked for, not a typo in a graph.
        check_source({"width": info["width"], "height": info["height"]})
        folder = isinstance(reader, ImageSequenceReader)
        sidecar = reader.fps_from if folder else None
    rate_from = None if sidecar is None else {"path": str(sidecar), "content": hash_file(sidecar)}
    return VideoClip(path=str(path), content=hash_path(path), info=info, fps=fps, allow_gaps=allow_gaps,
                     rate_from=rate_from, code=code)
