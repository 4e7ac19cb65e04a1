"""RGBA cue layers, and the by-path entry points ``open_frames`` / ``write_video``.

Alpha convention
    mcflow layers are (H, W, 4) uint8 RGBA with PREMULTIPLIED alpha (colour already multiplied by
    alpha, as the compositor blends). PNG and ProRes 4444 / QuickTime RLE files are read by After
    Effects and Nuke as straight (un-premultiplied) alpha, so :class:`LayerWriter` divides the
    colour by alpha before writing (fully transparent pixels get colour 0). :class:`PngSequenceWriter`
    writes exactly what it is given.

Image folders are read by :class:`~mcflow.io.folder.ImageSequenceReader` (numbering, gaps, frame
rate) and written by :class:`~mcflow.io.pngseq.PngSequenceWriter` (never over what mcflow did not
write); both are re-exported here.
"""
from __future__ import annotations

import os
from fractions import Fraction
from pathlib import Path
from typing import Iterable

import av
import numpy as np

from mcflow.io.folder import ImageSequenceReader
from mcflow.io.pngseq import PngSequenceWriter
from mcflow.io.video import VideoInfo, VideoReader
from mcflow.io.videowriter import AtomicContainer, VideoWriter, Writer, as_fps
from mcflow.io.yuv import BT709, RANGE_JPEG, RANGE_MPEG, WRITE_FLAGS

__all__ = ["ImageSequenceReader", "PngSequenceWriter", "LayerWriter", "unpremultiply",
           "open_frames", "write_video", "VIDEO_SUFFIXES"]

VIDEO_SUFFIXES = (".mp4", ".m4v", ".mov", ".mkv")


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


class MovLayerEncoder(AtomicContainer):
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
                                    src_color_range=RANGE_JPEG, dst_color_range=RANGE_MPEG,
                                    dst_color_trc=BT709, dst_color_primaries=BT709, interpolation=WRITE_FLAGS)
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
            self._out = MovLayerEncoder(self.path, width, height, as_fps(fps, self.path), time_base=time_base,
                                        codec=codec)
        elif suffix == "":
            self._out = PngSequenceWriter(self.path, width=width, height=height, fps=as_fps(fps, self.path))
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



def open_frames(path: str | os.PathLike, fps=None, *, allow_gaps: bool = False,
                quiet: bool = False) -> VideoReader | ImageSequenceReader:
    """Open a video file or an image folder as frames.

    ``fps`` is the frame rate of an image folder; without it the folder's sidecars give it, or it
    is an error (see :mod:`mcflow.io.folder`), as are gaps in its numbering unless
    ``allow_gaps``. A video file carries its own rate: an ``fps`` that differs from it is an
    error rather than silently ignored. What opening finds is said as warnings unless ``quiet``
    (the readers keep them in ``warnings``).
    """
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"{p}: no such video file or image folder")
    if p.is_dir():
        return ImageSequenceReader(p, fps=fps, allow_gaps=allow_gaps, quiet=quiet)
    reader = VideoReader(p, quiet=quiet)
    if fps is not None and as_fps(fps, p) != reader.info.fps:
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
        writer = PngSequenceWriter(p, width=info.width, height=info.height, fps=info.fps, **kw)
    else:
        raise ValueError(f"{p}: cannot write {suffix!r}; use {', '.join(VIDEO_SUFFIXES)} or a folder (no suffix)")
    with writer:
        for frame in frames:
            writer.write(frame)
    return writer.frames
