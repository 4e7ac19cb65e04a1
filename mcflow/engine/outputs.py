"""Where a run will write, checked before anything runs: outputs never destroy inputs.

Every output path is compared with every input path (and the cache): it may not be one, hold
one, or lie inside one, and no two outputs may overlap.  An output that already exists may be
replaced only when mcflow wrote it (the store's record of its outputs says so, by content), or
for a folder of frames, when it is empty or carries the manifest of mcflow's frame writer
(which checks it in full when it writes).  Its folder must be writable.  Paths are compared
after resolving symlinks, and by inode where both exist (hard links).
"""

from __future__ import annotations

import os
import stat
from dataclasses import dataclass
from pathlib import Path

FRAMES_MANIFEST = ".mcflow-frames.json"


class OutputError(ValueError):
    """An output path that would destroy something, or that cannot be written."""


@dataclass(frozen=True)
class Place:
    """A path a run reads or writes, and who names it (``"node 'write' (path: out.mp4)"``).

    ``folder``: an output that is a folder of frames (True), a file (False), or either, by its
    suffix, as the frame writers decide (None: no suffix means a folder).
    """

    path: Path
    who: str
    folder: bool | None = None

    @property
    def real(self) -> Path:
        return Path(os.path.realpath(self.path))


def _inside(a: Path, b: Path) -> bool:
    """``a`` is ``b`` or lies below it (both resolved)."""
    return a == b or b in a.parents


def _same_file(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def check_outputs(outputs: list[Place], inputs: list[Place], *, cache: Path | None, wrote) -> None:
    """Raise :class:`OutputError` naming both paths if an output would overwrite, delete or sit
    inside something it must not.

    Parameters
    ----------
    outputs, inputs : the places the run writes and reads.
    cache : the store root on this machine (None: the cache is on an object store).
    wrote : ``wrote(path) -> bool``, whether mcflow wrote exactly what is at ``path`` now.
    """
    cache_real = Path(os.path.realpath(cache)) if cache is not None else None
    for i, out in enumerate(outputs):
        o = out.real
        for inp in inputs:
            r = inp.real
            if o == r or _same_file(out.path, inp.path):
                raise OutputError(f"{out.who} would write over {inp.who}; choose another output path")
            if _inside(r, o):
                raise OutputError(f"{out.who} would hold {inp.who}; choose another output path")
            if _inside(o, r):
                raise OutputError(f"{out.who} is inside {inp.who}; write outside the inputs")
        if cache_real is not None and (_inside(o, cache_real) or _inside(cache_real, o)):
            raise OutputError(f"{out.who} overlaps the cache {cache}; choose another output path")
        for other in outputs[i + 1:]:
            p = other.real
            if _inside(o, p) or _inside(p, o):
                raise OutputError(f"{out.who} and {other.who} both write {'there' if o == p else 'into one folder'};"
                                  f" give each its own path")
        _check_target(out, wrote)


def _check_target(out: Place, wrote) -> None:
    p = out.path
    frames = p.suffix == "" if out.folder is None else out.folder
    try:
        st = os.stat(p)
    except (FileNotFoundError, NotADirectoryError):
        st = None
    except OSError as e:
        raise OutputError(f"{out.who}: cannot use {p}: {e.strerror}") from None
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            if not frames:
                raise OutputError(f"{out.who}: {p} is a folder; give a file name (with its suffix)")
            entries = os.listdir(p)
            if entries and FRAMES_MANIFEST not in entries and not wrote(p):
                raise OutputError(f"{out.who}: folder {p} holds files mcflow did not write; "
                                  f"give a new or empty folder")
        elif stat.S_ISREG(st.st_mode):
            if frames:
                raise OutputError(f"{out.who}: {p} is a file; frames are written into a folder (no suffix)")
            if not wrote(p):
                raise OutputError(f"{out.who}: {p} exists and mcflow did not write it (or it was changed since); "
                                  f"move it away or choose another output path")
        else:
            raise OutputError(f"{out.who}: {p} is not a regular file or folder; choose another output path")
    parent = p.absolute().parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise OutputError(f"{out.who}: {parent} is a file, so {p} cannot be made")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{out.who}: cannot write in {parent} (permission denied)")
