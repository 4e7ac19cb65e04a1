"""A folder of numbered images read as a clip: which files are its frames, and at what rate.

Frames
    The images (``.png .jpg .jpeg .bmp .tif .tiff .webp``; hidden names skipped, other files
    ignored) must be one numbered sequence: the same text around one number, e.g.
    ``00000.png ...`` or ``shot_1.jpg, shot_2.jpg, ... shot_10.jpg`` (padding may vary), in the
    order of that number. An image named otherwise (``cover.jpg`` beside ``00000.png ...``, or a
    ``.jpg`` among ``.png`` frames) is refused, naming it, rather than guessed into the clip; a
    folder with a single image is a one-frame clip whatever its name. A number used twice is
    refused. Missing numbers (``00005``-``00007`` absent) are refused with the numbers, unless
    ``allow_gaps``: then the frames there are joined up, with a warning.

Frame rate
    Images carry none. In order: the ``fps`` given; the manifest mcflow writes into its own
    frame folders (:mod:`mcflow.io.pngseq`); a ``meta.json`` with an ``"fps"`` in the folder; one
    in its parent folder (``CLIP/meta.json`` beside ``CLIP/frames/``). The first sidecar that
    has an ``"fps"`` key decides; ``"fps": null`` there means unknown, which is an error, as is
    finding none: the message says how to give it.
"""
from __future__ import annotations

import json
import os
import re
import struct
from fractions import Fraction
from pathlib import Path

import cv2
import numpy as np

from mcflow.io.pngseq import MANIFEST, read_manifest
from mcflow.io.probe import MAX_PIXELS, MAX_SIDE
from mcflow.io.video import VideoInfo, fps_text
from mcflow.io.videowriter import as_fps
from mcflow.log import warn

__all__ = ["ImageSequenceReader", "IMAGE_SUFFIXES", "as_fps", "numbered_frames", "folder_fps", "fps_sidecars"]

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")
_NUMBERED = re.compile(r"(.*?)(\d+)(\D*)")
_HOW = "give it: read_video param fps (e.g. --set NODE.fps=30), or {\"fps\": 30} in a meta.json beside the frames"


def _ranges(numbers: list[int], limit: int = 4) -> str:
    runs: list[list[int]] = []
    for n in numbers:
        if runs and n == runs[-1][1] + 1:
            runs[-1][1] = n
        else:
            runs.append([n, n])
    text = [f"{a}" if a == b else f"{a}-{b}" for a, b in runs[:limit]]
    if len(runs) > limit:
        text.append(f"{len(runs) - limit} more gaps")
    joined = text[0] if len(text) == 1 else ", ".join(text[:-1]) + " and " + text[-1]
    return ("frame " if len(numbers) == 1 else "frames ") + joined


def numbered_frames(folder: Path, *, allow_gaps: bool = False) -> tuple[list[Path], list[str]]:
    """The frame files of ``folder`` in order, and warnings (joined gaps); ValueError if they are
    not one numbered sequence (see the module docstring)."""
    images = [p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES and not p.name.startswith(".")
              and p.is_file()]
    if not images:
        named = " (a folder, though named like a video file)" if folder.suffix.lower() in (
            ".mp4", ".m4v", ".mov", ".mkv", ".avi", ".webm") else ""
        raise ValueError(f"{folder}: folder has no images{named} ({', '.join(IMAGE_SUFFIXES)})")
    if len(images) == 1:
        return images, []
    groups: dict[tuple[str, str, str], list[tuple[int, Path]]] = {}
    loose = []
    for p in images:
        m = _NUMBERED.fullmatch(p.stem)
        if m is None:
            loose.append(p.name)
            continue
        groups.setdefault((m.group(1), m.group(3), p.suffix.lower()), []).append((int(m.group(2)), p))
    main = max(groups.values(), key=len, default=[])
    others = loose + [p.name for g in groups.values() if g is not main for _, p in g]
    if others and not main:
        raise ValueError(f"{folder}: the images are not numbered ({', '.join(sorted(others)[:4])}"
                         f"{' ...' if len(others) > 4 else ''}); name them as one numbered sequence "
                         f"(00000.png, 00001.png, ...)")
    if others:
        like = f"{len(main)} like {min(main)[1].name}, but also " if main else ""
        listed = ", ".join(sorted(others)[:4]) + (f" and {len(others) - 4} more" if len(others) > 4 else "")
        raise ValueError(f"{folder}: the images are not all numbered the same way ({like}{listed}); "
                         f"keep one numbered sequence in the folder")
    main.sort(key=lambda np_: (np_[0], np_[1].name))
    for (a, pa), (b, pb) in zip(main, main[1:]):
        if a == b:
            raise ValueError(f"{folder}: frame number {a} is there twice ({pa.name}, {pb.name}); keep one")
    numbers = [n for n, _ in main]
    present = set(numbers)
    missing = [n for n in range(numbers[0], numbers[-1] + 1) if n not in present]
    notes = []
    if missing:
        what = f"{_ranges(missing)} {'is' if len(missing) == 1 else 'are'} missing"
        if not allow_gaps:
            raise ValueError(f"{folder}: {what} (numbering runs {numbers[0]}-{numbers[-1]}); restore them, or set "
                             f"read_video param allow_gaps: true to join up the {len(numbers)} frames there")
        notes.append(f"{folder}: {what}; the {len(numbers)} frames there are joined up (allow_gaps)")
    return [p for _, p in main], notes


def _sidecar_fps(path: Path) -> tuple[bool, Fraction | None]:
    """(whether ``path``, a meta.json, says anything about fps, the rate it gives)."""
    try:
        body = json.loads(path.read_bytes())
    except FileNotFoundError:
        return False, None
    except (OSError, ValueError) as e:
        raise ValueError(f"{path}: not valid JSON ({e}); fix it, or {_HOW}") from None
    if not isinstance(body, dict) or "fps" not in body:
        return False, None
    if body["fps"] is None:
        raise ValueError(f"{path.parent}: the frame rate is unknown ({path} says \"fps\": null); {_HOW}")
    return True, as_fps(body["fps"], f"{path}: \"fps\"")


def fps_sidecars(folder: Path) -> list[Path]:
    """The files that may give an image folder's frame rate, first one first (present or not)."""
    folder = Path(folder)
    return [folder / MANIFEST, folder / "meta.json", folder.parent / "meta.json"]


def folder_fps(folder: Path, fps=None) -> tuple[Fraction, Path | None, list[str]]:
    """(frame rate of an image folder, the sidecar it came from or None, warnings); see the module docstring."""
    if fps is not None:
        return as_fps(fps, folder), None, []
    notes = []
    manifest_path, *metas = fps_sidecars(folder)
    try:
        manifest = read_manifest(folder)
    except ValueError as e:
        manifest = None
        notes.append(f"{e}; ignored")
    if manifest is not None and manifest.get("fps") is not None:
        return as_fps(manifest["fps"], manifest_path), manifest_path, notes
    for meta in metas:
        said, rate = _sidecar_fps(meta)
        if said:
            return rate, meta, notes
    raise ValueError(f"{folder}: a folder of images has no frame rate; {_HOW}")


def _png_size(data: np.ndarray) -> tuple[int, int] | None:
    if data.size >= 24 and bytes(data[:8]) == b"\x89PNG\r\n\x1a\n" and bytes(data[12:16]) == b"IHDR":
        return struct.unpack(">II", bytes(data[16:24]))
    return None


class ImageSequenceReader:
    """Frames of a folder of numbered images as (H, W, 3) uint8 RGB (see the module docstring).

    ``time_base`` is ``1/fps``, so frame ``i`` has pts ``i``. ``fps_from`` is the sidecar file
    the rate was read from (None when given). ``warnings`` holds what opening found; they are
    also said with :func:`mcflow.log.warn` unless ``quiet``.
    """

    def __init__(self, path: str | os.PathLike, fps=None, *, allow_gaps: bool = False, quiet: bool = False):
        self.path = Path(path)
        if not self.path.is_dir():
            raise FileNotFoundError(f"{self.path}: no such image folder")
        self.files, self.warnings = numbered_frames(self.path, allow_gaps=allow_gaps)
        rate, self.fps_from, notes = folder_fps(self.path, fps)
        self.warnings += notes
        h, w = self._read(0).shape[:2]
        self.info = VideoInfo(width=w, height=h, frames=len(self.files), fps=rate, time_base=1 / rate)
        if not quiet:
            for message in self.warnings:
                warn(message)

    def _read(self, t: int) -> np.ndarray:
        f = self.files[t]
        # imdecode(fromfile) instead of imread: works for any path encoding, and fails loudly.
        data = np.fromfile(f, dtype=np.uint8)
        if data.size == 0:
            raise ValueError(f"{f}: the image file is empty (0 bytes)")
        size = _png_size(data)
        if size is not None and (not 0 < size[0] <= MAX_SIDE or not 0 < size[1] <= MAX_SIDE
                                 or size[0] * size[1] > MAX_PIXELS):
            raise ValueError(f"{f}: the PNG declares a size of {size[0]}x{size[1]}; the file is damaged")
        level = cv2.utils.logging.getLogLevel()
        cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)   # our message says it once
        try:
            bgr = cv2.imdecode(data, cv2.IMREAD_COLOR)
        except cv2.error:
            bgr = None
        finally:
            cv2.utils.logging.setLogLevel(level)
        if bgr is None:
            raise ValueError(f"{f}: not a readable image (damaged or cut short)")
        return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)

    def __len__(self) -> int:
        return len(self.files)

    def __getitem__(self, t: int) -> np.ndarray:
        t = int(t)
        if not 0 <= t < len(self.files):
            raise IndexError(f"{self.path}: frame {t} out of range 0..{len(self.files) - 1}")
        rgb = self._read(t)
        if rgb.shape[:2] != (self.info.height, self.info.width):
            raise ValueError(f"{self.files[t]}: size {rgb.shape[1]}x{rgb.shape[0]} differs from the first "
                             f"image's {self.info.width}x{self.info.height}; all frames must be one size")
        return rgb

    def __iter__(self):
        for t in range(len(self)):
            yield self[t]

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self) -> str:
        return f"ImageSequenceReader({str(self.path)!r}, {len(self)} frames at {fps_text(self.info.fps)} fps)"
