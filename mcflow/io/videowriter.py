"""Video files out through PyAV: H.264 at the exact frame size, written whole or not at all.

Frames are converted by :mod:`mcflow.io.yuv` (BT.709 limited range, tagged on the stream). An
even-sized frame is yuv420p; an odd width or height is yuv444p (x264 High 4:4:4, no chroma
subsampling), so the file decodes at exactly that size in any player, with no padding.

A file is written under an owned temporary name beside its target (:func:`mcflow.atomic.temp_beside`:
the name holds the writer's pid), fsynced and renamed over the target on ``close``; ``abort``
removes it. Temporaries of the same target whose writer process is gone (a ``kill -9``) are
removed when the next writer of that target starts, and nothing else.
"""
from __future__ import annotations

import numbers
import os
from fractions import Fraction
from pathlib import Path

import av
import numpy as np
from av.video.reformatter import VideoReformatter

from mcflow.atomic import fsync_dir, remove_stale, temp_beside
from mcflow.io.yuv import BT709, RANGE_MPEG, rgb_to_i420, rgb_to_yuv444

__all__ = ["Writer", "AtomicContainer", "VideoWriter", "as_fps"]

_FORMATS = {".mp4": "mp4", ".m4v": "mp4", ".mov": "mov", ".mkv": "matroska"}


def as_fps(fps, where: object = None) -> Fraction:
    """A positive frame rate as a Fraction (floats to the nearest 1/100000); ValueError naming ``where``."""
    bad = ValueError(f"{f'{where}: ' if where is not None else ''}fps must be a positive number, got {fps!r}")
    if isinstance(fps, bool) or not isinstance(fps, (numbers.Real, str)):
        raise bad
    if not isinstance(fps, (numbers.Rational, str)):
        fps = float(fps)   # numpy floats and other reals
    try:
        f = Fraction(fps).limit_denominator(100000) if isinstance(fps, float) else Fraction(fps)
    except (ValueError, ZeroDivisionError, OverflowError):
        raise bad from None
    if f <= 0:
        raise bad
    return f


class Writer:
    """A writer used in ``with``: closed (finished) on success, aborted (no file left) on error.

    Subclasses set ``path``, count ``frames``, hold ``_open`` while writing and provide
    ``_finish`` (make the output appear whole) and ``abort``; a writer dropped without being
    closed is aborted, so no hidden temporary is left behind.
    """

    _open = False
    frames = 0

    def close(self) -> None:
        """Finish the output; with no frames written nothing appears (ValueError)."""
        if not self._open:
            return
        if self.frames == 0:
            self.abort()
            raise ValueError(f"{self.path}: no frames were written")
        try:
            self._finish()
        except BaseException:
            self.abort()
            raise
        self._open = False

    def _finish(self) -> None:
        raise NotImplementedError

    def abort(self) -> None:
        raise NotImplementedError

    def __del__(self):
        if getattr(self, "_open", False):
            self.abort()

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.close()
        else:
            self.abort()


class AtomicContainer(Writer):
    """One video stream written to an owned temporary name next to ``path``; ``close`` fsyncs and renames."""

    def __init__(self, path, width: int, height: int, fps: Fraction, time_base: Fraction | None,
                 suffixes: tuple[str, ...]):
        self.path = Path(path)
        suffix = self.path.suffix.lower()
        if suffix not in suffixes:
            raise ValueError(f"{self.path}: unsupported video suffix {suffix!r}; use one of {', '.join(suffixes)}")
        if not (isinstance(width, (int, np.integer)) and isinstance(height, (int, np.integer))
                and width > 0 and height > 0):
            raise ValueError(f"{self.path}: frame size must be positive integers, got {width}x{height}")
        if self.path.is_dir():
            raise ValueError(f"{self.path}: is a folder; give a video file name, or a path without a suffix "
                             f"for PNG frames")
        self.width, self.height = int(width), int(height)
        self.fps = as_fps(fps, self.path)
        if time_base is None:
            # The 90 kHz MPEG clock when every frame lands on it (all common rates), else 1/fps.
            time_base = Fraction(1, 90000) if (90000 / self.fps).denominator == 1 else 1 / self.fps
        self.time_base = Fraction(time_base)
        self.frames = 0
        self.path.parent.mkdir(parents=True, exist_ok=True)
        remove_stale(self.path)
        self._tmp = temp_beside(self.path)
        fmt = _FORMATS[suffix]
        options = {"fflags": "+bitexact"}  # no encoder/version strings, no random Matroska UIDs
        if fmt in ("mp4", "mov"):
            options |= {"movflags": "use_metadata_tags", "video_track_timescale": str(self.time_base.denominator)}
        self._c = av.open(str(self._tmp), "w", format=fmt, options=options)
        self._sws = VideoReformatter()
        self._open = True

    def _add_video(self, codec: str, width: int, height: int, pix_fmt: str, options: dict, tags: bool):
        s = self._c.add_stream(codec, rate=self.fps)
        s.width, s.height, s.pix_fmt = width, height, pix_fmt
        s.time_base = self.time_base
        s.codec_context.time_base = self.time_base
        if tags:
            cc = s.codec_context
            cc.colorspace, cc.color_primaries, cc.color_trc, cc.color_range = BT709, BT709, BT709, RANGE_MPEG
        s.options = options
        self._vs = s

    def _encode(self, frame: av.VideoFrame) -> None:
        frame.pts = round(self.frames / self.fps / self.time_base)
        frame.time_base = self.time_base
        for pkt in self._vs.encode(frame):
            self._c.mux(pkt)
        self.frames += 1
        self._after_packets()

    def _after_packets(self, final: bool = False) -> None:
        pass

    def _finish(self) -> None:
        for pkt in self._vs.encode():
            self._c.mux(pkt)
        self._after_packets(final=True)
        self._c.close()
        with open(self._tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(self._tmp, self.path)
        fsync_dir(self.path.parent)

    def abort(self) -> None:
        self._open = False
        try:
            self._c.close()
        except Exception:  # noqa: BLE001 - a half-written container may fail to finish; it is dropped anyway
            pass
        self._tmp.unlink(missing_ok=True)

    def _check(self, frame: np.ndarray, channels: int) -> np.ndarray:
        frame = np.asarray(frame)
        if frame.dtype != np.uint8 or frame.shape != (self.height, self.width, channels):
            raise ValueError(f"{self.path}: expected a ({self.height}, {self.width}, {channels}) uint8 frame, "
                             f"got {frame.shape} {frame.dtype}")
        return frame


class VideoWriter(AtomicContainer):
    """H.264 (libx264, BT.709 limited range, tagged) into .mp4/.mov/.mkv, atomically, at the exact size.

    Even sizes are yuv420p; an odd width or height is yuv444p (High 4:4:4), which needs no padding.
    Frames are (H, W, 3) uint8 RGB. ``audio_from``: a file whose first audio stream is copied
    packet for packet (same codec, time base and timestamps) into the output, if it has one.
    """

    def __init__(self, path, width, height, fps: Fraction, *, time_base: Fraction | None = None,
                 audio_from: str | os.PathLike | None = None, crf: int = 18, preset: str = "medium"):
        super().__init__(path, width, height, fps, time_base, (".mp4", ".m4v", ".mov", ".mkv"))
        self.pix_fmt = "yuv420p" if self.width % 2 == 0 and self.height % 2 == 0 else "yuv444p"
        try:
            # mbtree off: x264's macroblock-tree is float code whose SIMD variants round differently
            # (output then depends on the CPU), and its AVX-512 path gave run-to-run differences on
            # our VMs. Everything else in x264 is bit-exact, so the bytes are reproducible.
            self._add_video("libx264", self.width, self.height, self.pix_fmt,
                            {"crf": str(int(crf)), "preset": str(preset), "x264-params": "mbtree=0"}, tags=True)
            self._audio_in = self._audio_out = self._audio_pkts = self._audio_next = None
            if audio_from is not None:
                self._open_audio(Path(audio_from))
        except BaseException:
            self.abort()
            raise

    def _open_audio(self, src: Path) -> None:
        if not src.is_file():
            raise FileNotFoundError(f"{src}: no such file to take audio from")
        self._audio_in = av.open(str(src))
        if not self._audio_in.streams.audio:
            self._audio_in.close()
            self._audio_in = None
            return
        ain = self._audio_in.streams.audio[0]
        self._audio_out = self._c.add_stream_from_template(ain)
        self._audio_pkts = self._audio_packets(ain)
        self._audio_next = next(self._audio_pkts, None)

    def _audio_packets(self, ain):
        # A damaged or cut source stops its audio where it stops being readable.
        packets = self._audio_in.demux(ain)
        while True:
            try:
                pkt = next(packets)
            except (StopIteration, av.error.FFmpegError):
                return
            if pkt.size > 0 and not pkt.is_corrupt:
                yield pkt

    def _after_packets(self, final: bool = False) -> None:
        # Interleave: copy the audio packets that start before the video written so far.
        until = float(self.frames / self.fps)
        while self._audio_next is not None:
            pkt = self._audio_next
            ts = pkt.dts if pkt.dts is not None else pkt.pts
            if not final and ts is not None and float(ts * pkt.time_base) >= until:
                break
            pkt.stream = self._audio_out
            self._c.mux(pkt)
            self._audio_next = next(self._audio_pkts, None)
        if final and self._audio_in is not None:
            self._audio_in.close()
            self._audio_in = None

    def write(self, frame: np.ndarray) -> None:
        """Append one (H, W, 3) uint8 RGB frame."""
        frame = self._check(frame, 3)
        if self.pix_fmt == "yuv420p":
            vf = av.VideoFrame.from_ndarray(rgb_to_i420(frame), format="yuv420p")
        else:
            vf = av.VideoFrame.from_ndarray(rgb_to_yuv444(frame), format="yuv444p")
        vf.colorspace, vf.color_range = BT709, RANGE_MPEG
        self._encode(vf)

    def abort(self) -> None:
        if getattr(self, "_audio_in", None) is not None:
            self._audio_in.close()
            self._audio_in = None
        super().abort()
