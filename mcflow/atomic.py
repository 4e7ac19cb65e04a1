"""Files that appear whole or not at all, written beside their target under an owned temporary name.

Every file mcflow writes outside its cache (videos, pictures, JSON) is first written to
``.NAME.mcflow-tmp-HOST-PID-RANDOM.SUFFIX`` in the target's folder, fsynced and renamed over the
target, so a kill at any instant leaves the old file or the new one, never half of one.  The
host and pid in the name say whose it is: :func:`remove_stale` deletes the temporaries of a
target whose writer process on this host is gone (a ``kill -9`` leaves them) and nothing else.
Pure: the standard library (and OpenCV to encode a picture).
"""

from __future__ import annotations

import contextlib
import os
import re
import socket
import uuid
from pathlib import Path

_TAG = "mcflow-tmp"


def host_tag() -> str:
    """This machine's name as it appears in temporary names (letters and digits)."""
    # The host is part of the owner: on a shared folder, another machine's live writer has a pid
    # that means nothing here.
    return re.sub(r"[^A-Za-z0-9]", "", socket.gethostname())[:32] or "host"


def temp_beside(target: str | os.PathLike) -> Path:
    """A fresh temporary name in ``target``'s folder, owned by this process on this host."""
    p = Path(target)
    return p.with_name(f".{p.stem}.{_TAG}-{host_tag()}-{os.getpid()}-{uuid.uuid4().hex[:12]}{p.suffix}")


def _pattern(target: Path) -> re.Pattern:
    return re.compile(rf"^\.{re.escape(target.stem)}\.{_TAG}-([A-Za-z0-9]+)-(\d+)-[0-9a-f]{{12}}"
                      rf"{re.escape(target.suffix)}$")


def pid_alive(pid: int) -> bool:
    """Whether a process ``pid`` exists (on this machine)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale(target: str | os.PathLike) -> list[Path]:
    """Delete the temporaries of ``target`` left by writers that no longer run; return them.

    Only names made by :func:`temp_beside` for this very target are considered, and only those
    whose pid is not a live process (files, or folders a frame writer filled).
    """
    p = Path(target)
    folder = p.parent if str(p.parent) else Path(".")
    pat = _pattern(p)
    removed = []
    try:
        entries = list(folder.iterdir())
    except (FileNotFoundError, NotADirectoryError, PermissionError):
        return removed
    for q in entries:
        m = pat.match(q.name)
        if not m or m.group(1) != host_tag() or pid_alive(int(m.group(2))):
            continue   # not one of ours, another host's, or its writer (this process too) still at work
        with contextlib.suppress(OSError):
            if q.is_dir() and not q.is_symlink():
                _remove_tree(q)
            else:
                q.unlink()
            removed.append(q)
    return removed


def _remove_tree(folder: Path) -> None:
    # A temporary folder holds only what one writer put there; no symlinks are followed.
    for q in folder.iterdir():
        if q.is_dir() and not q.is_symlink():
            _remove_tree(q)
        else:
            q.unlink()
    folder.rmdir()


def fsync_dir(folder: str | os.PathLike) -> None:
    """Make a rename inside ``folder`` durable."""
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def write_bytes(target: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``target`` atomically (parents created); return the target."""
    p = Path(target)
    p.parent.mkdir(parents=True, exist_ok=True)
    remove_stale(p)
    tmp = temp_beside(p)
    try:
        with open(tmp, "xb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, p)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    fsync_dir(p.parent if str(p.parent) else ".")
    return p


def write_text(target: str | os.PathLike, text: str) -> Path:
    """:func:`write_bytes` of UTF-8 text."""
    return write_bytes(target, text.encode("utf-8"))


def write_image(target: str | os.PathLike, rgb) -> Path:
    """An (H, W, 3) uint8 RGB image to a PNG/JPG file atomically (by the target's suffix)."""
    import cv2

    suffix = Path(target).suffix.lower() or ".png"
    ok, buf = cv2.imencode(suffix, cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    if not ok:
        raise ValueError(f"{target}: cannot encode a {suffix} picture")
    return write_bytes(target, buf.tobytes())
