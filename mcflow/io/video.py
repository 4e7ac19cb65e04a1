"""Video files in and out through PyAV, with explicit colour handling and exact frame indexing.

Colour
    Written H.264 is BT.709, limited ("tv"/MPEG) range, and the stream is tagged so (matrix,
    primaries, transfer, range); RGB -> YUV is :mod:`mcflow.io.yuv`'s own exact conversion. On
    read the stream's tagged matrix and range are used; an untagged stream is taken as BT.709
    when it is at least 720 lines high, else BT.601 (what players do), and limited range unless
    its pixel format is a full-range ``yuvj*`` one.

Odd frame sizes
    4:2:0 chroma needs even sizes, so a frame of odd width or height is written as yuv444p
    (x264's High 4:4:4 profile: no chroma subsampling) at its exact size, which every decoder
    shows as it is. Even sizes stay yuv420p. Files of older mcflow versions, padded by one
    column/row with the true size in the container metadata ``mcflow_size = "WxH"``, are still
    cropped back on read.

What the reader checks
    A display matrix (phones' rotation) is applied, so frames come out upright, with a warning.
    The frames that can be read are compared with what the container declares, and a shortfall
    (a cut file) is a warning with both numbers; a variable frame rate is a warning with the
    measured spread (the clip is read, and later written, at its average constant rate). A frame
    that cannot be decoded is an error naming it; no read waits on anything but the file.

Time
    Frame ``i`` gets ``pts = round(i / fps / time_base)``. MP4/MOV keep the requested time base
    (the track timescale is set to its denominator); Matroska always stores milliseconds, so a
    ``.mkv`` reads back with ``time_base = 1/1000``.

Writing (H.264, layers' containers) is in :mod:`mcflow.io.videowriter`; ``VideoWriter`` is
re-exported here.
"""
from __future__ import annotations

import bisect
import os
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import av
import numpy as np
from av.video.reformatter import VideoReformatter

from mcflow.io.probe import MAX_PIXELS, MAX_SIDE, declared_frames, frame_steps, mp4_diagnosis, orientation_of
from mcflow.io.videowriter import AtomicContainer, VideoWriter, Writer
from mcflow.io.yuv import MATRIX, RANGE_JPEG, RANGE_MPEG, READ_FLAGS
from mcflow.log import warn

__all__ = ["VideoInfo", "VideoReader", "VideoWriter", "Writer", "AtomicContainer", "SIZE_KEY", "fps_text"]

SIZE_KEY = "mcflow_size"   # true size of a frame padded to even by mcflow < 0.2


def fps_text(fps: Fraction) -> str:
    """``30`` or ``29.97``: a frame rate as people write it."""
    return str(fps.numerator) if fps.denominator == 1 else f"{float(fps):.3f}".rstrip("0")


@dataclass(frozen=True)
class VideoInfo:
    """What a frame source is: size in pixels, exact frame count, frame rate, time base, audio.

    ``audio`` is the path of a file whose audio stream should be carried into an output, or None.
    """

    width: int
    height: int
    frames: int
    fps: Fraction
    time_base: Fraction
    audio: str | None = None

    def to_json(self) -> dict:
        return {"width": self.width, "height": self.height, "frames": self.frames,
                "fps": f"{self.fps.numerator}/{self.fps.denominator}",
                "time_base": f"{self.time_base.numerator}/{self.time_base.denominator}",
                "audio": self.audio}

    @classmethod
    def from_json(cls, d) -> "VideoInfo":
        return cls(width=int(d["width"]), height=int(d["height"]), frames=int(d["frames"]),
                   fps=Fraction(d["fps"]), time_base=Fraction(d["time_base"]), audio=d.get("audio"))


def _yuv_source(frame: av.VideoFrame) -> tuple[str, int]:
    """Matrix and range to decode ``frame`` with: its tags, else what players assume."""
    matrix = MATRIX.get(int(frame.colorspace))
    if matrix is None:
        matrix = "ITU709" if frame.height >= 720 else "ITU601"
    rng = int(frame.color_range)
    if rng not in (RANGE_MPEG, RANGE_JPEG):
        rng = RANGE_JPEG if frame.format.name.startswith("yuvj") else RANGE_MPEG
    return matrix, rng


def _check_size(path: Path, w: int, h: int) -> None:
    if w <= 0 or h <= 0:
        raise ValueError(f"{path}: the video declares an empty frame size ({w}x{h}); the file is damaged")
    if w > MAX_SIDE or h > MAX_SIDE or w * h > MAX_PIXELS:
        raise ValueError(f"{path}: the video declares a frame size of {w}x{h}, beyond any real camera "
                         f"(at most {MAX_SIDE} a side, {MAX_PIXELS >> 20} Mpx); the file is damaged")


class VideoReader:
    """Exact, random-access frames of a video file as (H, W, 3) uint8 RGB arrays, upright.

    The frame index is built once by demuxing (no decoding): frame ``t`` is the packet with the
    ``t``-th smallest pts. Reading ``t, t+1, ...`` keeps one decoder running and never seeks; a
    backward jump, or a forward one past a keyframe, seeks to the keyframe at or before ``t`` and
    decodes forward until the frame whose pts is exactly that of ``t``.

    ``warnings`` holds what opening found (rotation, truncation, variable rate); they are also
    said with :func:`mcflow.log.warn` unless ``quiet``.
    """

    def __init__(self, path: str | os.PathLike, *, quiet: bool = False):
        self.path = Path(path)
        self.warnings: list[str] = []
        self._last_rgb: tuple[int, np.ndarray] | None = None   # the frame last converted
        if not self.path.exists():
            raise FileNotFoundError(f"{self.path}: no such video file")
        if not self.path.is_file():
            raise ValueError(f"{self.path}: not a regular file; give a video file or a folder of images")
        if self.path.stat().st_size == 0:
            raise ValueError(f"{self.path}: the file is empty (0 bytes), not a video")
        try:
            self._c = av.open(str(self.path))
        except av.error.FFmpegError as e:
            why = mp4_diagnosis(self.path) or f"{e.strerror or e}"
            raise ValueError(f"{self.path}: not a readable video file: {why}") from None
        self._damage: str | None = None
        self._told_corrupt, self._opening = False, True
        try:
            self._open()
        except BaseException:
            self._c.close()
            raise
        self._opening = False
        if not quiet:
            for message in self.warnings:
                warn(message)

    def _open(self) -> None:
        if not self._c.streams.video:
            only = " (only audio)" if self._c.streams.audio else ""
            raise ValueError(f"{self.path}: the file has no video stream{only}")
        self._vs = self._c.streams.video[0]
        self._vs.thread_type = "AUTO"
        cc = self._vs.codec_context
        if cc.width and cc.height:
            _check_size(self.path, cc.width, cc.height)
        self._sws = VideoReformatter()
        self._pts, self._keys, packets = self._index()
        if not self._pts:
            listed = declared_frames(self._c, self._vs, Fraction(self._vs.guessed_rate or 0))
            cut = f"it holds none of the {listed[0]} frames it lists: the file is cut short" if listed and listed[0] \
                else "the video stream has no frames"
            raise ValueError(f"{self.path}: {cut}")
        self._at = {p: i for i, p in enumerate(self._pts)}
        fps = self._frame_rate()
        self._gen = None
        self._cur: av.VideoFrame | None = None
        self._cur_idx = -1
        self._crop = None
        self._orient = None
        try:
            first = self._frame(0)
        except ValueError:
            _check_size(self.path, cc.width, cc.height)   # a declared 0x0 is the better message
            raise ValueError(f"{self.path}: its first frame cannot be decoded"
                             f"{f' ({self._damage})' if self._damage else ''}; the file is damaged") from None
        width, height = first.width, first.height
        _check_size(self.path, width, height)
        meta = {k.lower(): v for k, v in self._c.metadata.items()}
        if SIZE_KEY in meta:   # written padded by an older mcflow
            try:
                w, h = (int(v) for v in meta[SIZE_KEY].lower().split("x"))
            except ValueError:
                w = h = 0
            if 0 < w <= width and 0 < h <= height and (w, h) != (width, height):
                width, height, self._crop = w, h, (w, h)
        self._orient = orientation_of(first, self.path)
        if self._orient.swaps:
            width, height = height, width
        if not self._orient.upright:
            self.warnings.append(f"{self.path}: {self._orient.describe()} to upright, as its display matrix asks")
        self.info = VideoInfo(width=width, height=height, frames=len(self._pts), fps=fps,
                              time_base=Fraction(self._vs.time_base),
                              audio=str(self.path) if self._c.streams.audio else None)
        declared = declared_frames(self._c, self._vs, fps)
        if declared is not None:
            count, exact = declared
            if packets < count - (0 if exact else 1):
                about = "" if exact else "about "
                self.warnings.append(f"{self.path} is truncated or damaged: only {len(self._pts)} of {about}"
                                     f"{count - (packets - len(self._pts))} frames can be read")
        spread = frame_steps(self._pts, self.info.time_base, fps)
        if spread is not None:
            lo, hi = spread
            self.warnings.append(f"{self.path} has a variable frame rate (frames {lo * 1000:.1f} to {hi * 1000:.1f} "
                                 f"ms apart); it is read at a constant {fps_text(fps)} fps (its average), so "
                                 f"outputs have even frame timing")

    def _frame_rate(self) -> Fraction:
        """The stream's clean nominal rate (25, 30000/1001) where the timestamps agree with it to
        their rounding (a coarse time base makes them jitter), else the rate they measure: for a
        variable rate, the average."""
        n, tb = len(self._pts), Fraction(self._vs.time_base)
        span = self._pts[-1] - self._pts[0]   # ticks
        if n < 2 or span <= 0:
            return Fraction(self._vs.guessed_rate or self._vs.average_rate or 1 / tb)
        for rate in (self._vs.guessed_rate, self._vs.average_rate):
            if rate and abs(span - (n - 1) / (Fraction(rate) * tb)) <= 1:
                return Fraction(rate)
        return (n - 1) / (span * tb)

    def _index(self) -> tuple[list[int], list[int], int]:
        """(sorted pts, keyframe indices, packets the stream holds): by demuxing, no decoding.

        Packets cut short at the end of a truncated file (flagged corrupt) are left out.
        """
        pts, keys, corrupt, packets = [], set(), [], 0
        try:
            for pkt in self._c.demux(self._vs):
                if pkt.size == 0:
                    continue
                packets += 1
                if pkt.is_discard:
                    continue
                if pkt.pts is None:
                    return self._index_by_decoding()
                pts.append(pkt.pts)
                corrupt.append(pkt.is_corrupt)
                if pkt.is_keyframe:
                    keys.add(pkt.pts)
        except av.error.FFmpegError as e:   # unreadable from here on: what came before is the clip
            self._damage = e.strerror or str(e)
        while corrupt and corrupt[-1]:
            corrupt.pop()
            keys.discard(pts.pop())
            packets -= 1
        pts.sort()
        at = {p: i for i, p in enumerate(pts)}
        key_idx = sorted({at[p] for p in keys} | ({0} if pts else set()))
        return pts, key_idx, packets

    def _index_by_decoding(self) -> tuple[list[int], list[int], int]:
        # No packet pts (some AVI/raw streams): count decoded frames; only frame 0 is a safe seek target.
        self._c.seek(0, backward=True)
        pts = [f.pts if f.pts is not None else f.best_effort_timestamp for f in self._decoded()]
        if any(p is None for p in pts):
            raise ValueError(f"{self.path}: frames carry no timestamps; cannot index them exactly")
        return sorted(pts), [0], len(pts)

    def __len__(self) -> int:
        return len(self._pts)

    def _decoded(self):
        """Frames from the current demux position on; damaged packets are skipped and noted."""
        packets = self._c.demux(self._vs)
        while True:
            try:
                pkt = next(packets)
            except StopIteration:
                return
            except av.error.FFmpegError as e:
                self._damage = e.strerror or str(e)
                return
            try:
                frames = self._vs.decode(pkt)
            except av.error.FFmpegError as e:
                self._damage = e.strerror or str(e)
                continue
            yield from frames

    def _rgb(self, frame: av.VideoFrame, t: int) -> np.ndarray:
        matrix, rng = _yuv_source(frame)
        rgb = self._sws.reformat(frame, format="rgb24", src_colorspace=matrix, dst_colorspace=matrix,
                                 src_color_range=rng, dst_color_range=RANGE_JPEG,
                                 interpolation=READ_FLAGS).to_ndarray()
        if self._crop is not None:
            rgb = np.ascontiguousarray(rgb[:self._crop[1], :self._crop[0]])
        rgb = self._orient.apply(rgb)
        if not rgb.flags.c_contiguous:   # odd widths: rgb24 rows are padded to an aligned stride
            rgb = np.ascontiguousarray(rgb)
        if rgb.shape[:2] != (self.info.height, self.info.width):
            raise ValueError(f"{self.path}: frame {t} is {rgb.shape[1]}x{rgb.shape[0]}, but the video starts at "
                             f"{self.info.width}x{self.info.height}; mcflow needs one frame size: re-encode it "
                             f"(e.g. ffmpeg -i {self.path.name} -vf scale={self.info.width}:{self.info.height} "
                             f"fixed.mp4)")
        return rgb

    def _seek(self, k: int) -> None:
        try:
            self._c.seek(self._pts[k], stream=self._vs, backward=True, any_frame=False)
        except av.error.FFmpegError as e:
            raise ValueError(f"{self.path}: cannot seek to frame {k} ({e.strerror or e}); "
                             f"the file is damaged") from None
        self._gen = self._decoded()
        self._cur, self._cur_idx = None, -1

    def _decode_to(self, t: int) -> tuple[bool, int | None]:
        """Decode on until frame ``t``: (found, index of the first frame decoded, if any)."""
        first = None
        for frame in self._gen:
            ts = frame.pts if frame.pts is not None else frame.best_effort_timestamp
            idx = self._at.get(ts)
            if idx is None:
                continue
            first = idx if first is None else first
            self._cur, self._cur_idx = frame, idx
            if idx >= t:
                return idx == t, first
        self._gen = None
        return False, first

    def _frame(self, t: int) -> av.VideoFrame:
        if self._cur is not None and self._cur_idx == t:
            return self._cur
        ki = bisect.bisect_right(self._keys, t) - 1
        seeked = self._gen is None or t < self._cur_idx or self._keys[ki] > self._cur_idx + 1
        if seeked:
            self._seek(self._keys[ki])
        self._damage = None
        blank = 0   # seeks after which nothing at all decoded
        while True:
            found, first = self._decode_to(t)
            if found:
                break
            if not seeked:             # decoding on went wrong: start again from the keyframe
                self._seek(self._keys[ki])
                seeked = True
                continue
            # A demuxer may land past the target (its seek index is by dts): back off one keyframe.
            # Anything else (frames before t came out, then t did not; or, twice, nothing at all)
            # means t is not in the file: each try decodes to the end, so they stay few.
            blank += first is None
            if ki > 0 and (first is not None and first > t or first is None and blank < 2):
                ki -= 1
                self._seek(self._keys[ki])
                continue
            why = f": the file is damaged there ({self._damage})" if self._damage else ""
            raise ValueError(f"{self.path}: frame {t} cannot be decoded{why}; repair or re-encode the file")
        if self._cur.is_corrupt and not self._told_corrupt:
            self._told_corrupt = True
            message = f"{self.path}: frame {t} is damaged; it was decoded with its errors concealed and may show blocks"
            if self._opening:
                self.warnings.append(message)
            else:
                warn(message)
        return self._cur

    def __getitem__(self, t: int) -> np.ndarray:
        t = int(t)
        if not 0 <= t < len(self._pts):
            raise IndexError(f"{self.path}: frame {t} out of range 0..{len(self._pts) - 1}")
        # The per-frame nodes of one frame (render, composite) each read frame t: converted once,
        # handed out as copies (a caller may draw on its frame).
        last = self._last_rgb
        if last is None or last[0] != t:
            last = self._last_rgb = (t, self._rgb(self._frame(t), t))
        return last[1].copy()

    def __iter__(self):
        for t in range(len(self)):
            yield self[t]

    def close(self) -> None:
        self._gen = self._cur = None
        self._c.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
