"""Video files in and out through PyAV, with explicit colour handling and exact frame indexing.

Colour
    Written H.264 is BT.709, limited ("tv"/MPEG) range, and the stream is tagged so (matrix,
    primaries, transfer, range). RGB -> YUV goes through swscale with the source and destination
    matrix and range given explicitly, because PyAV's default conversion is BT.601 whatever the
    stream says. On read the stream's tagged matrix and range are used; an untagged stream is
    taken as BT.709 when it is at least 720 lines high, else BT.601 (what players do), and
    limited range unless its pixel format is a full-range ``yuvj*`` one.

Odd frame sizes
    4:2:0 chroma needs even sizes (H.264 can only crop in steps of two there), so a frame of odd
    width or height is padded by one replicated edge column/row. The true size is stored in the
    container metadata as ``mcflow_size = "WxH"`` and :class:`VideoReader` crops it back. Other
    players show the padded frame, whose extra column/row repeats the edge.

Time
    Frame ``i`` gets ``pts = round(i / fps / time_base)``. MP4/MOV keep the requested time base
    (the track timescale is set to its denominator); Matroska always stores milliseconds, so a
    ``.mkv`` reads back with ``time_base = 1/1000``.
"""
from __future__ import annotations

import bisect
import os
import uuid
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import av
import numpy as np
from av.video.reformatter import Interpolation, VideoReformatter

__all__ = ["VideoInfo", "VideoReader", "VideoWriter", "SIZE_KEY"]

SIZE_KEY = "mcflow_size"
# ACCURATE_RND and BITEXACT keep conversions exact to the level and identical across runs. In
# FFmpeg 8, YUV -> RGB with ACCURATE_RND but without FULL_CHR_H_INT is off by ~2-3 levels
# (mid grey 128 reads back as 126), so the read path always adds FULL_CHR_H_INT.
_WRITE_FLAGS = (Interpolation.BILINEAR | Interpolation.ACCURATE_RND | Interpolation.BITEXACT
                | Interpolation.FULL_CHR_H_INP)
_READ_FLAGS = (Interpolation.BILINEAR | Interpolation.ACCURATE_RND | Interpolation.BITEXACT
               | Interpolation.FULL_CHR_H_INT)
_BT709 = 1  # AVCOL_SPC/PRI/TRC_BT709
_RANGE_MPEG, _RANGE_JPEG = 1, 2
# AVColorSpace -> swscale matrix name; 5 (BT470BG) and 6 (SMPTE170M) are both BT.601.
_MATRIX = {1: "ITU709", 4: "FCC", 5: "ITU601", 6: "ITU601", 7: "SMPTE240M", 9: "BT2020", 10: "BT2020"}
_FORMATS = {".mp4": "mp4", ".m4v": "mp4", ".mov": "mov", ".mkv": "matroska"}


def rgb_to_i420(rgb: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 RGB (H, W even) -> (3H/2, W) uint8 I420, BT.709 limited range.

    Chroma is sited as H.264 and MPEG-2 expect ("left": co-sited with the even luma
    columns, between the two rows): a [1 2 1]/4 filter across, a mean of two rows down.
    swscale's RGB -> yuv420p averages pixel pairs instead (chroma between the columns),
    which decoders then read half a pixel to the left: colour edges moved 0.5 px per
    round trip.  Here they stay put.
    """
    f = rgb.astype(np.float32) * (1.0 / 255.0)
    r, g, b = f[..., 0], f[..., 1], f[..., 2]
    ey = 0.2126 * r + 0.7152 * g + 0.0722 * b
    cb = (b - ey) / 1.8556
    cr = (r - ey) / 1.5748
    h, w = ey.shape
    out = np.empty((h * 3 // 2, w), np.uint8)
    out[:h] = np.clip(np.rint(16.0 + 219.0 * ey), 0, 255)
    for i, c in enumerate((cb, cr)):
        v = 0.5 * (c[0::2] + c[1::2])                      # rows 2j, 2j+1 -> between them
        left = np.concatenate([v[:, :1], v[:, 1:-1:2]], axis=1) if w > 2 else v[:, :1]
        sub = 0.25 * left + 0.5 * v[:, 0::2] + 0.25 * v[:, 1::2]   # columns 2k-1, 2k, 2k+1 -> at 2k
        plane = np.clip(np.rint(128.0 + 224.0 * sub), 0, 255).astype(np.uint8).reshape(-1)
        n = plane.size
        out[h:].reshape(-1)[i * n:(i + 1) * n] = plane
    return out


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
    matrix = _MATRIX.get(int(frame.colorspace))
    if matrix is None:
        matrix = "ITU709" if frame.height >= 720 else "ITU601"
    rng = int(frame.color_range)
    if rng not in (_RANGE_MPEG, _RANGE_JPEG):
        rng = _RANGE_JPEG if frame.format.name.startswith("yuvj") else _RANGE_MPEG
    return matrix, rng


class VideoReader:
    """Exact, random-access frames of a video file as (H, W, 3) uint8 RGB arrays.

    The frame index is built once by demuxing (no decoding): frame ``t`` is the packet with the
    ``t``-th smallest pts. Reading ``t, t+1, ...`` keeps one decoder running and never seeks; a
    backward jump, or a forward one past a keyframe, seeks to the keyframe at or before ``t`` and
    decodes forward until the frame whose pts is exactly that of ``t``.
    """

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        if not self.path.is_file():
            raise FileNotFoundError(f"{self.path}: no such video file")
        try:
            self._c = av.open(str(self.path))
        except av.error.FFmpegError as e:
            raise ValueError(f"{self.path}: not a readable video file ({e})") from None
        if not self._c.streams.video:
            self._c.close()
            raise ValueError(f"{self.path}: the file has no video stream")
        self._vs = self._c.streams.video[0]
        self._vs.thread_type = "AUTO"
        self._sws = VideoReformatter()
        self._pts, self._keys = self._index()
        if not self._pts:
            self._c.close()
            raise ValueError(f"{self.path}: the video stream has no frames")
        self._at = {p: i for i, p in enumerate(self._pts)}
        cc = self._vs.codec_context
        width, height = cc.width, cc.height
        meta = {k.lower(): v for k, v in self._c.metadata.items()}
        if SIZE_KEY in meta:
            w, h = (int(v) for v in meta[SIZE_KEY].lower().split("x"))
            if 0 < w <= width and 0 < h <= height:
                width, height = w, h
        fps = self._frame_rate()
        self.info = VideoInfo(width=width, height=height, frames=len(self._pts), fps=Fraction(fps),
                              time_base=Fraction(self._vs.time_base),
                              audio=str(self.path) if self._c.streams.audio else None)
        self._gen = None
        self._cur: av.VideoFrame | None = None
        self._cur_idx = -1

    def _frame_rate(self) -> Fraction:
        # r_frame_rate is the clean nominal rate (25, 30000/1001) even when a coarse time base
        # makes the timestamps jitter; the measured average wins where the two disagree (VFR).
        avg, nominal = self._vs.average_rate, self._vs.guessed_rate
        if nominal and (not avg or abs(float(nominal / avg) - 1) < 0.01):
            return Fraction(nominal)
        if avg:
            return Fraction(avg)
        return 1 / Fraction(self._vs.time_base)

    def _index(self) -> tuple[list[int], list[int]]:
        pts, keys = [], []
        for pkt in self._c.demux(self._vs):
            if pkt.size == 0 or pkt.is_discard:
                continue
            if pkt.pts is None:
                return self._index_by_decoding()
            pts.append(pkt.pts)
            if pkt.is_keyframe:
                keys.append(pkt.pts)
        pts.sort()
        at = {p: i for i, p in enumerate(pts)}
        key_idx = sorted({at[p] for p in keys} | ({0} if pts else set()))
        return pts, key_idx

    def _index_by_decoding(self) -> tuple[list[int], list[int]]:
        # No packet pts (some AVI/raw streams): count decoded frames; only frame 0 is a safe seek target.
        self._c.seek(0, backward=True)
        pts = [f.pts if f.pts is not None else f.best_effort_timestamp for f in self._c.decode(self._vs)]
        if any(p is None for p in pts):
            raise ValueError(f"{self.path}: frames carry no timestamps; cannot index them exactly")
        return sorted(pts), [0]

    def __len__(self) -> int:
        return len(self._pts)

    def _rgb(self, frame: av.VideoFrame) -> np.ndarray:
        matrix, rng = _yuv_source(frame)
        rgb = self._sws.reformat(frame, format="rgb24", src_colorspace=matrix, dst_colorspace=matrix,
                                 src_color_range=rng, dst_color_range=_RANGE_JPEG,
                                 interpolation=_READ_FLAGS).to_ndarray()
        w, h = self.info.width, self.info.height
        if rgb.shape[0] != h or rgb.shape[1] != w:
            rgb = np.ascontiguousarray(rgb[:h, :w])
        return rgb

    def _seek(self, k: int) -> None:
        self._c.seek(self._pts[k], stream=self._vs, backward=True, any_frame=False)
        self._gen = self._c.decode(self._vs)
        self._cur, self._cur_idx = None, -1

    def _decode_to(self, t: int) -> bool:
        for frame in self._gen:
            ts = frame.pts if frame.pts is not None else frame.best_effort_timestamp
            idx = self._at.get(ts)
            if idx is None:
                continue
            self._cur, self._cur_idx = frame, idx
            if idx >= t:
                return idx == t
        self._gen = None
        return False

    def __getitem__(self, t: int) -> np.ndarray:
        t = int(t)
        if not 0 <= t < len(self._pts):
            raise IndexError(f"{self.path}: frame {t} out of range 0..{len(self._pts) - 1}")
        if self._cur is not None and self._cur_idx == t:
            return self._rgb(self._cur)
        ki = bisect.bisect_right(self._keys, t) - 1
        seeked = self._gen is None or t < self._cur_idx or self._keys[ki] > self._cur_idx + 1
        if seeked:
            self._seek(self._keys[ki])
        # A demuxer may land past the target (its seek index is by dts): back off one keyframe at a time.
        while not self._decode_to(t):
            if seeked and ki == 0:
                raise ValueError(f"{self.path}: frame {t} could not be decoded")
            ki -= 1 if seeked else 0
            self._seek(self._keys[ki])
            seeked = True
        return self._rgb(self._cur)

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


class Writer:
    """A writer used in ``with``: closed (finished) on success, aborted (no file left) on error."""

    def close(self) -> None:
        raise NotImplementedError

    def abort(self) -> None:
        raise NotImplementedError

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.close()
        else:
            self.abort()


class _AtomicContainer(Writer):
    """One video stream written to a temporary name next to ``path``; ``close`` fsyncs and renames."""

    def __init__(self, path, width: int, height: int, fps: Fraction, time_base: Fraction | None,
                 suffixes: tuple[str, ...]):
        self.path = Path(path)
        suffix = self.path.suffix.lower()
        if suffix not in suffixes:
            raise ValueError(f"{self.path}: unsupported video suffix {suffix!r}; use one of {', '.join(suffixes)}")
        if not (isinstance(width, (int, np.integer)) and isinstance(height, (int, np.integer))
                and width > 0 and height > 0):
            raise ValueError(f"{self.path}: frame size must be positive integers, got {width}x{height}")
        self.width, self.height = int(width), int(height)
        self.fps = Fraction(fps)
        if self.fps <= 0:
            raise ValueError(f"{self.path}: fps must be positive, got {fps}")
        if time_base is None:
            # The 90 kHz MPEG clock when every frame lands on it (all common rates), else 1/fps.
            time_base = Fraction(1, 90000) if (90000 / self.fps).denominator == 1 else 1 / self.fps
        self.time_base = Fraction(time_base)
        self.frames = 0
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._tmp = self.path.with_name(f".{self.path.stem}.tmp-{uuid.uuid4().hex[:12]}{self.path.suffix}")
        fmt = _FORMATS[suffix]
        options = {"fflags": "+bitexact"}  # no encoder/version strings, no random Matroska UIDs
        if fmt in ("mp4", "mov"):
            options |= {"movflags": "use_metadata_tags", "video_track_timescale": str(self.time_base.denominator)}
        self._c = av.open(str(self._tmp), "w", format=fmt, options=options)
        self._c.metadata[SIZE_KEY] = f"{self.width}x{self.height}"
        self._sws = VideoReformatter()
        self._open = True

    def _add_video(self, codec: str, width: int, height: int, pix_fmt: str, options: dict, tags: bool):
        s = self._c.add_stream(codec, rate=self.fps)
        s.width, s.height, s.pix_fmt = width, height, pix_fmt
        s.time_base = self.time_base
        s.codec_context.time_base = self.time_base
        if tags:
            cc = s.codec_context
            cc.colorspace, cc.color_primaries, cc.color_trc, cc.color_range = _BT709, _BT709, _BT709, _RANGE_MPEG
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

    def close(self) -> None:
        if not self._open:
            return
        if self.frames == 0:
            self.abort()
            raise ValueError(f"{self.path}: no frames were written")
        try:
            for pkt in self._vs.encode():
                self._c.mux(pkt)
            self._after_packets(final=True)
            self._c.close()
            with open(self._tmp, "rb+") as f:
                os.fsync(f.fileno())
            os.replace(self._tmp, self.path)
            dfd = os.open(self.path.parent, os.O_RDONLY)
            try:
                os.fsync(dfd)
            finally:
                os.close(dfd)
        except BaseException:
            self.abort()
            raise
        self._open = False

    def abort(self) -> None:
        self._open = False
        try:
            self._c.close()
        except Exception:  # noqa: BLE001 - a half-written container may fail to finish; it is dropped anyway
            pass
        self._tmp.unlink(missing_ok=True)


    def __del__(self):
        # Never closed (no `with`, an exception on the way): leave no hidden temporary file behind.
        if getattr(self, "_open", False):
            self.abort()

    def _check(self, frame: np.ndarray, channels: int) -> np.ndarray:
        frame = np.asarray(frame)
        if frame.dtype != np.uint8 or frame.shape != (self.height, self.width, channels):
            raise ValueError(f"{self.path}: expected a ({self.height}, {self.width}, {channels}) uint8 frame, "
                             f"got {frame.shape} {frame.dtype}")
        return frame


class VideoWriter(_AtomicContainer):
    """H.264 (libx264, yuv420p, BT.709 limited range, tagged) into .mp4/.mov/.mkv, atomically.

    Frames are (H, W, 3) uint8 RGB. ``audio_from``: a file whose first audio stream is copied
    packet for packet (same codec, time base and timestamps) into the output, if it has one.
    """

    def __init__(self, path, width, height, fps: Fraction, *, time_base: Fraction | None = None,
                 audio_from: str | os.PathLike | None = None, crf: int = 18, preset: str = "medium"):
        super().__init__(path, width, height, fps, time_base, (".mp4", ".m4v", ".mov", ".mkv"))
        self._pw, self._ph = self.width + self.width % 2, self.height + self.height % 2
        try:
            # mbtree off: x264's macroblock-tree is float code whose SIMD variants round differently
            # (output then depends on the CPU), and its AVX-512 path gave run-to-run differences on
            # our VMs. Everything else in x264 is bit-exact, so the bytes are reproducible.
            self._add_video("libx264", self._pw, self._ph, "yuv420p",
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
        self._audio_pkts = (p for p in self._audio_in.demux(ain) if p.size > 0)
        self._audio_next = next(self._audio_pkts, None)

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
        if (self._pw, self._ph) != (self.width, self.height):
            frame = np.pad(frame, ((0, self._ph - self.height), (0, self._pw - self.width), (0, 0)), mode="edge")
        vf = av.VideoFrame.from_ndarray(rgb_to_i420(frame), format="yuv420p")
        vf.colorspace, vf.color_range = _BT709, _RANGE_MPEG
        self._encode(vf)

    def abort(self) -> None:
        if getattr(self, "_audio_in", None) is not None:
            self._audio_in.close()
            self._audio_in = None
        super().abort()
