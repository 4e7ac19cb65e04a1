"""Source op: a video file or a folder of images, streamed with exact frame indexing."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..engine.hashing import hash_path, hash_struct
from ..engine.node import File, node

_READERS: dict[tuple[str, Any], Any] = {}


@dataclass(frozen=True)
class VideoClip:
    """A clip on disk, identified by its content; frames are decoded on demand."""

    path: str
    content: str
    info: dict[str, Any]
    fps: float | None = None

    def _reader(self):
        k = (self.path, self.fps)
        if k not in _READERS:
            from ..io import open_frames

            _READERS[k] = open_frames(self.path, fps=self.fps)
        return _READERS[k]

    def __len__(self) -> int:
        return int(self.info["frames"])

    def frame_hash(self, t: int) -> str:
        return hash_struct(["mcflow.VideoFrame/1", self.content, t])

    def get(self, t: int):
        return self._reader()[t]

    def __iter__(self):
        for t in range(len(self)):
            yield self.get(t)


@node()
def read_video(*, path: File, fps: float | None = None) -> VideoClip:
    """A video file (mp4, mov, mkv, ...) or a folder of PNG/JPG frames."""
    from ..io import open_frames

    with open_frames(path, fps=fps) as reader:
        info = reader.info.to_json()
    return VideoClip(path=str(path), content=hash_path(path), info=info, fps=fps)
