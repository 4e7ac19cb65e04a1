"""PNG frame folders written whole or not at all, that never destroy what mcflow did not write.

The manifest
    Every folder :class:`PngSequenceWriter` fills holds ``.mcflow-frames.json``::

        {"format": "mcflow-frames", "version": 1, "fps": "30/1" | null,
         "width": W, "height": H, "channels": 3 | 4,
         "frames": [{"name": "00000.png", "size": BYTES, "xxh3_128": HEX}, ...]}

    It says exactly what mcflow put there, so a later write may replace those files, and tells
    :class:`~mcflow.io.folder.ImageSequenceReader` the frame rate.

The rule
    A writer fills only a new or empty folder, or one holding nothing but what its manifest
    lists, each file with its listed size and content hash (a listed frame the user deleted is
    fine: there is nothing of theirs to lose). Anything else in the folder (another file, a
    changed frame, a damaged manifest) is refused before any frame is made, naming the folder
    and what is in the way; nothing is deleted that the manifest does not list with its current
    content.

Whole or not at all
    Frames go into an owned temporary folder beside the target (:func:`mcflow.atomic.temp_beside`,
    so a later writer removes it if this process is killed). When the last frame and the manifest
    are in, the folder is checked again and the two folders trade places in one step
    (``renameat2(RENAME_EXCHANGE)``; where the system lacks it, two renames); the old set, now under
    the temporary name, is then deleted file by file, each only if it still has its listed content.
"""
from __future__ import annotations

import contextlib
import ctypes
import errno
import json
import os
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import xxhash

from mcflow.atomic import fsync_dir, remove_stale, temp_beside
from mcflow.io.videowriter import Writer, as_fps
from mcflow.log import warn

__all__ = ["PngSequenceWriter", "MANIFEST", "read_manifest"]

MANIFEST = ".mcflow-frames.json"
FORMAT, VERSION = "mcflow-frames", 1


def _digest_bytes(data: bytes) -> str:
    return xxhash.xxh3_128_hexdigest(data)


def _digest_file(path: Path) -> str:
    h = xxhash.xxh3_128()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _names(items, n: int = 3) -> str:
    items = sorted(items)
    more = f" and {len(items) - n} more" if len(items) > n else ""
    return ", ".join(items[:n]) + more


def read_manifest(folder: Path) -> dict | None:
    """The manifest of ``folder``, or None if it has none; ValueError if it is not a valid one."""
    path = Path(folder) / MANIFEST
    try:
        body = json.loads(path.read_bytes())
    except FileNotFoundError:
        return None
    except (OSError, ValueError) as e:
        raise ValueError(f"{path}: not a readable manifest ({e})") from None
    ok = (isinstance(body, dict) and body.get("format") == FORMAT and body.get("version") == VERSION
          and isinstance(body.get("frames"), list)
          and all(isinstance(f, dict) and isinstance(f.get("name"), str) and "/" not in f["name"]
                  and isinstance(f.get("size"), int) and isinstance(f.get("xxh3_128"), str)
                  for f in body["frames"]))
    if not ok:
        raise ValueError(f"{path}: not a manifest of mcflow frames (format {FORMAT} version {VERSION})")
    return body


def _replaceable(folder: Path) -> dict | None:
    """What a writer may replace in ``folder``: None (nothing there) or ``{name: (size, hash)}``
    of exactly its contents. Raises ValueError naming what is in the way."""
    if not folder.exists() and not folder.is_symlink():
        return None
    if not folder.is_dir():
        raise ValueError(f"{folder}: exists and is not a folder; PNG frames need a folder (or a new path)")
    entries = set(os.listdir(folder))
    if not entries:
        return {}
    refuse = "; write into a new or empty folder, or move {} away"
    if MANIFEST not in entries:
        raise ValueError(f"{folder}: holds files mcflow did not write ({_names(entries)})" + refuse.format("them"))
    try:
        manifest = read_manifest(folder)
    except ValueError:
        raise ValueError(f"{folder}: its {MANIFEST} is damaged, so what mcflow wrote there is not known"
                         + refuse.format("the folder")) from None
    listed = {f["name"]: (f["size"], f["xxh3_128"]) for f in manifest["frames"]}
    problems = []
    foreign = entries - set(listed) - {MANIFEST}
    if foreign:
        problems.append(f"it holds files mcflow did not write ({_names(foreign)})")
    changed = []
    for name in sorted(set(listed) & entries):
        p = folder / name
        size, digest = listed[name]
        if p.is_symlink() or not p.is_file() or p.stat().st_size != size or _digest_file(p) != digest:
            changed.append(name)
    if changed:
        problems.append(f"frames changed since mcflow wrote them ({_names(changed)})")
    if problems:
        raise ValueError(f"{folder}: not replaced: {'; '.join(problems)}" + refuse.format("those"))
    listed[MANIFEST] = (None, _digest_file(folder / MANIFEST))
    return listed


_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _exchange(a: Path, b: Path) -> None:
    """Swap two paths in one step (Linux ``renameat2``); OSError(ENOSYS/EINVAL/...) where unsupported."""
    fn = getattr(ctypes.CDLL(None, use_errno=True), "renameat2", None) if sys.platform.startswith("linux") else None
    if fn is None:
        raise OSError(errno.ENOSYS, "renameat2 is not available")
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    if fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) != 0:
        e = ctypes.get_errno()
        raise OSError(e, os.strerror(e), str(b))


def _swap_in(new: Path, target: Path) -> Path | None:
    """Put folder ``new`` at ``target``; return where the old ``target`` went (None if there was none)."""
    if not target.exists():
        os.rename(new, target)
        return None
    try:
        _exchange(new, target)
        return new
    except OSError as e:
        if e.errno not in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP):
            raise
    old = target.with_name(f".{target.name}.mcflow-old-{os.getpid()}-{time.time_ns()}")
    os.rename(target, old)
    os.rename(new, target)
    return old


def _remove_listed(old: Path, listed: dict, target: Path) -> None:
    """Delete from ``old`` each file ``listed`` still has, with its listed content; keep anything else."""
    for name, (size, digest) in listed.items():
        p = old / name
        with contextlib.suppress(OSError):
            if p.is_file() and not p.is_symlink() and (size is None or p.stat().st_size == size) \
                    and _digest_file(p) == digest:
                p.unlink()
    try:
        old.rmdir()
    except OSError:   # something arrived while the new frames were written: keep it, visibly
        kept = target.with_name(f"{target.name}.kept-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}")
        os.rename(old, kept)
        warn(f"{target}: files that appeared in it while mcflow wrote were kept in {kept}")


class PngSequenceWriter(Writer):
    """RGB or RGBA uint8 frames to ``path/00000.png``, ``00001.png``, ...: the folder appears whole on ``close``.

    See the module docstring for which folders it may replace. ``fps`` is recorded in the
    manifest, where readers of the folder find it. ``abort`` leaves the target as it was.
    """

    def __init__(self, path: str | os.PathLike, *, width: int | None = None, height: int | None = None,
                 compression: int = 3, fps=None):
        self.path = Path(path)
        if self.path.is_symlink():   # write where the link points; the link stays
            self.path = Path(os.path.realpath(self.path))
        self.fps = None if fps is None else as_fps(fps, self.path)
        _replaceable(self.path)   # refuse early, before any frame is made
        self.width, self.height = width, height
        self._channels: int | None = None
        self._params = [cv2.IMWRITE_PNG_COMPRESSION, int(compression)]
        self._entries: list[dict] = []
        self.frames = 0
        self.path.parent.mkdir(parents=True, exist_ok=True)
        remove_stale(self.path)
        self._tmp = temp_beside(self.path)
        self._tmp.mkdir()
        self._open = True

    def write(self, frame: np.ndarray) -> None:
        """Append one (H, W, 3) RGB or (H, W, 4) RGBA uint8 frame."""
        if not self._open:
            raise ValueError(f"{self.path}: writer is closed")
        frame = np.asarray(frame)
        if frame.dtype != np.uint8 or frame.ndim != 3 or frame.shape[2] not in (3, 4):
            raise ValueError(f"{self.path}: expected an (H, W, 3|4) uint8 frame, got {frame.shape} {frame.dtype}")
        if self.width is None:
            self.height, self.width = frame.shape[:2]
        if frame.shape[:2] != (self.height, self.width) or frame.shape[2] != (self._channels or frame.shape[2]):
            raise ValueError(f"{self.path}: frame {self.frames} is {frame.shape}, expected "
                             f"({self.height}, {self.width}, {self._channels or '3|4'})")
        self._channels = frame.shape[2]
        code = cv2.COLOR_RGB2BGR if self._channels == 3 else cv2.COLOR_RGBA2BGRA
        ok, buf = cv2.imencode(".png", cv2.cvtColor(frame, code), self._params)
        if not ok:
            raise ValueError(f"{self.path}: PNG encoding failed for frame {self.frames}")
        data = buf.tobytes()
        name = f"{self.frames:05d}.png"
        with open(self._tmp / name, "xb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        self._entries.append({"name": name, "size": len(data), "xxh3_128": _digest_bytes(data)})
        self.frames += 1

    def _finish(self) -> None:
        fps = None if self.fps is None else f"{self.fps.numerator}/{self.fps.denominator}"
        body = {"format": FORMAT, "version": VERSION, "fps": fps, "width": self.width, "height": self.height,
                "channels": self._channels, "frames": self._entries}
        with open(self._tmp / MANIFEST, "x", encoding="utf-8") as f:
            json.dump(body, f, indent=1, sort_keys=True)
            f.flush()
            os.fsync(f.fileno())
        fsync_dir(self._tmp)
        listed = _replaceable(self.path)   # again: the folder may have changed while frames were made
        old = _swap_in(self._tmp, self.path)
        self._swapped = True   # the temporary name may now hold the old set: abort keeps off it
        fsync_dir(self.path.parent)
        if old is not None:
            _remove_listed(old, listed or {}, self.path)

    def abort(self) -> None:
        self._open = False
        tmp = getattr(self, "_tmp", None)
        if tmp is None or getattr(self, "_swapped", False) or not tmp.is_dir():
            return
        for p in tmp.iterdir():   # only this writer's frames and manifest are in it
            with contextlib.suppress(OSError):
                p.unlink()
        with contextlib.suppress(OSError):
            tmp.rmdir()
