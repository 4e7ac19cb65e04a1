"""Image folders in and out, RGBA cue layers, and the by-path entry points ``open_frames`` / ``write_video``.

Alpha convention
    mcflow layers are (H, W, 4) uint8 RGBA with PREMULTIPLIED alpha (colour already multiplied by
    alpha, as the compositor blends). PNG and ProRes 4444 / QuickTime RLE files are read by After
    Effects and Nuke as straight (un-premultiplied) alpha, so :class:`LayerWriter` divides the
    colour by alpha before writing (fully transparent pixels get colour 0). :class:`PngSequenceWriter`
    writes exactly what it is given.
"""
from __future__ import annotations

import os
import re
import uuid
from fractions import Fraction
from pathlib import Path
from typing import Iterable

import av
import cv2
import numpy as np

from mcflow.io.video import (_BT709, Writer, _RANGE_JPEG, _RANGE_MPEG, _WRITE_FLAGS, VideoInfo, VideoReader,
                             VideoWriter, _AtomicContainer)

__all__ = ["ImageSequenceReader", "PngSequenceWriter", "LayerWriter", "unpremultiply",
           "open_frames", "write_video"]

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")
VIDEO_SUFFIXES = (".mp4", ".m4v", ".mov", ".mkv")
_FRAME_NAME = re.compile(r"^\d{5,}\.png$")


def _natural_key(name: str) -> list:
    # re.split with a group alternates text and digit runs, so keys compare position by position.
    return [int(part) if i % 2 else part.lower() for i, part in enumerate(re.split(r"(\d+)", name))]


def _as_fraction(fps) -> Fraction:
    f = Fraction(fps).limit_denominator(100000) if isinstance(fps, float) else Fraction(fps)
    if f <= 0:
        raise ValueError(f"fps must be positive, got {fps}")
    return f


def _fsync_dir(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class ImageSequenceReader:
    """Frames of a folder of images (PNG, JPG, ...), in natural sort order, as (H, W, 3) uint8 RGB.

    Hidden files (names starting with '.') are skipped. ``fps`` is not stored in images, so it is
    given (default 24); ``time_base`` is ``1/fps``, so frame ``i`` has pts ``i``.
    """

    def __init__(self, path: str | os.PathLike, fps=24):
        self.path = Path(path)
        if not self.path.is_dir():
            raise FileNotFoundError(f"{self.path}: no such image folder")
        self.files = sorted((p for p in self.path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES
                             and not p.name.startswith(".") and p.is_file()),
                            key=lambda p: _natural_key(p.name))
        if not self.files:
            raise ValueError(f"{self.path}: folder has no images ({', '.join(IMAGE_SUFFIXES)})")
        fps = _as_fraction(fps)
        h, w = self._read(0).shape[:2]
        self.info = VideoInfo(width=w, height=h, frames=len(self.files), fps=fps, time_base=1 / fps)

    def _read(self, t: int) -> np.ndarray:
        f = self.files[t]
        # imdecode(fromfile) instead of imread: works for any path encoding, and fails loudly.
        data = np.fromfile(f, dtype=np.uint8)
        bgr = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
        if bgr is None:
            raise ValueError(f"{f}: not a readable image")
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
                             f"image's {self.info.width}x{self.info.height}")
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


class PngSequenceWriter(Writer):
    """RGB or RGBA uint8 frames to ``path/00000.png``, ``00001.png``, ...; each file appears atomically.

    The folder holds one sequence: on ``close``, numbered PNGs that this writer did not write
    (left by an earlier, longer run) are removed. ``abort`` removes the files written so far.
    """

    def __init__(self, path: str | os.PathLike, *, width: int | None = None, height: int | None = None,
                 compression: int = 3):
        self.path = Path(path)
        if self.path.exists() and not self.path.is_dir():
            raise ValueError(f"{self.path}: exists and is not a folder; PNG frames need a folder")
        self._made = not self.path.exists()
        self.path.mkdir(parents=True, exist_ok=True)
        self.width, self.height = width, height
        self._channels: int | None = None
        self._params = [cv2.IMWRITE_PNG_COMPRESSION, int(compression)]
        self.written: list[Path] = []
        self.frames = 0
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
        final = self.path / f"{self.frames:05d}.png"
        tmp = self.path / f".{final.name}.tmp-{uuid.uuid4().hex[:12]}"
        try:
            with open(tmp, "wb") as f:
                f.write(buf.tobytes())
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, final)
        finally:
            tmp.unlink(missing_ok=True)
        self.written.append(final)
        self.frames += 1

    def close(self) -> None:
        if not self._open:
            return
        self._open = False
        mine = {p.name for p in self.written}
        for p in self.path.iterdir():
            if _FRAME_NAME.match(p.name) and p.name not in mine:
                p.unlink()
        _fsync_dir(self.path)

    def abort(self) -> None:
        self._open = False
        for p in self.written:
            p.unlink(missing_ok=True)
        self.written.clear()
        if self._made and not any(self.path.iterdir()):
            self.path.rmdir()



def unpremultiply(layer: np.ndarray) -> np.ndarray:
    """Premultiplied RGBA -> straight RGBA.

    Parameters
    ----------
    layer : (H, W, 4) uint8
        RGBA with colour premultiplied by alpha (0..255 both).

    Returns
    -------
    (H, W, 4) uint8
        Same alpha; colour ``round(c * 255 / a)`` clipped to 255, and 0 where ``a == 0``.
    """
    layer = np.asarray(layer)
    if layer.dtype != np.uint8 or layer.ndim != 3 or layer.shape[2] != 4:
        raise ValueError(f"expected an (H, W, 4) uint8 layer, got {layer.shape} {layer.dtype}")
    a = layer[..., 3:4].astype(np.uint32)
    c = layer[..., :3].astype(np.uint32)
    straight = np.where(a > 0, (c * 255 + a // 2) // np.maximum(a, 1), 0)
    out = np.empty_like(layer)
    out[..., :3] = np.minimum(straight, 255)
    out[..., 3] = layer[..., 3]
    return out


class MovLayerEncoder(_AtomicContainer):
    """Straight-alpha RGBA frames into a .mov: ProRes 4444 (yuva444p10le, BT.709) or QuickTime RLE (argb).

    Used by :class:`LayerWriter`, which un-premultiplies first.
    """

    def __init__(self, path, width, height, fps: Fraction, *, time_base: Fraction | None = None,
                 codec: str = "prores_ks"):
        super().__init__(path, width, height, fps, time_base, (".mov",))
        try:
            if codec == "prores_ks":
                self._pix = "yuva444p10le"
                self._add_video("prores_ks", self.width, self.height, self._pix,
                                {"profile": "4444", "alpha_bits": "16", "vendor": "apl0"}, tags=True)
            elif codec == "qtrle":
                self._pix = "argb"
                self._add_video("qtrle", self.width, self.height, self._pix, {}, tags=False)
            else:
                raise ValueError(f"{self.path}: layer codec must be 'prores_ks' or 'qtrle', got {codec!r}")
        except BaseException:
            self.abort()
            raise

    def write(self, frame: np.ndarray) -> None:
        """Append one (H, W, 4) uint8 straight-alpha RGBA frame."""
        vf = av.VideoFrame.from_ndarray(np.ascontiguousarray(self._check(frame, 4)), format="rgba")
        if self._pix == "argb":
            vf = self._sws.reformat(vf, format="argb")
        else:
            vf = self._sws.reformat(vf, format=self._pix, src_colorspace="ITU709", dst_colorspace="ITU709",
                                    src_color_range=_RANGE_JPEG, dst_color_range=_RANGE_MPEG,
                                    dst_color_trc=_BT709, dst_color_primaries=_BT709, interpolation=_WRITE_FLAGS)
        self._encode(vf)


class LayerWriter(Writer):
    """A premultiplied RGBA cue layer written for compositing in After Effects / Nuke.

    ``path`` ending in ``.mov``: ProRes 4444 with alpha (``codec="prores_ks"``, yuva444p10le,
    BT.709 tagged) or QuickTime RLE (``codec="qtrle"``, 8-bit ARGB, lossless). A path without a
    suffix: a folder of RGBA PNGs ``00000.png, 00001.png, ...``. Frames are (H, W, 4) uint8 with
    premultiplied alpha; the files get straight alpha (see :func:`unpremultiply`).
    """

    def __init__(self, path: str | os.PathLike, width: int, height: int, fps=Fraction(24), *,
                 time_base: Fraction | None = None, codec: str = "prores_ks"):
        self.path = Path(path)
        suffix = self.path.suffix.lower()
        if suffix == ".mov":
            self._out = MovLayerEncoder(self.path, width, height, _as_fraction(fps), time_base=time_base,
                                        codec=codec)
        elif suffix == "":
            self._out = PngSequenceWriter(self.path, width=width, height=height)
        else:
            raise ValueError(f"{self.path}: a layer is written to a .mov file or a folder (no suffix), "
                             f"not {suffix!r}")
        self.width, self.height = width, height

    @property
    def frames(self) -> int:
        return self._out.frames

    def write(self, frame: np.ndarray) -> None:
        """Append one (H, W, 4) uint8 premultiplied RGBA frame."""
        frame = np.asarray(frame)
        if frame.shape != (self.height, self.width, 4):
            raise ValueError(f"{self.path}: expected a ({self.height}, {self.width}, 4) uint8 layer, got {frame.shape}")
        self._out.write(unpremultiply(frame))

    def close(self) -> None:
        self._out.close()

    def abort(self) -> None:
        self._out.abort()



def open_frames(path: str | os.PathLike, fps=None) -> VideoReader | ImageSequenceReader:
    """Open a video file or an image folder as frames.

    ``fps`` is the frame rate of an image folder (default 24). A video file carries its own rate:
    an ``fps`` that differs from it is an error rather than silently ignored.
    """
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"{p}: no such video file or image folder")
    if p.is_dir():
        return ImageSequenceReader(p, fps=24 if fps is None else fps)
    reader = VideoReader(p)
    if fps is not None and _as_fraction(fps) != reader.info.fps:
        reader.close()
        raise ValueError(f"{p}: fps={fps} given, but the video runs at {reader.info.fps}; "
                         f"drop fps for video files")
    return reader


def write_video(path: str | os.PathLike, frames: Iterable[np.ndarray], info: VideoInfo, **kw) -> int:
    """Write RGB frames by path: .mp4/.m4v/.mov/.mkv -> H.264 (:class:`VideoWriter`), no suffix -> PNG folder.

    Size, frame rate, time base and audio (``info.audio``, unless ``audio_from=`` is passed) come
    from ``info``; other keywords go to the writer. Returns the number of frames written. On an
    exception nothing is left behind (the partial output is aborted).
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix in VIDEO_SUFFIXES:
        kw.setdefault("audio_from", info.audio)
        writer = VideoWriter(p, info.width, info.height, info.fps, time_base=info.time_base, **kw)
    elif suffix == "":
        writer = PngSequenceWriter(p, width=info.width, height=info.height, **kw)
    else:
        raise ValueError(f"{p}: cannot write {suffix!r}; use {', '.join(VIDEO_SUFFIXES)} or a folder (no suffix)")
    with writer:
        for frame in frames:
            writer.write(frame)
    return writer.frames
