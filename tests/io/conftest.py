"""Shared helpers for the io tests: synthetic clips with known content, written by raw PyAV."""
from fractions import Fraction
from pathlib import Path

import av
import numpy as np
import pytest

DATA = Path(__file__).parents[2].parent / "shared" / "data"
PATCHES = ((200, 30, 90), (20, 200, 120), (128, 128, 128))
BITS = 6  # frame index encoded in 6 black/white blocks: up to 64 frames


def patch_frame(w: int, h: int) -> np.ndarray:
    """Three flat vertical patches of PATCHES colours."""
    f = np.empty((h, w, 3), np.uint8)
    for k, c in enumerate(PATCHES):
        f[:, k * w // 3:(k + 1) * w // 3] = c
    return f


def patch_centres(w: int, h: int) -> list[tuple[int, int]]:
    """(x, y) of the middle of each patch, far from the chroma-subsampled borders."""
    return [((2 * k + 1) * w // 6, h // 2) for k in range(3)]


def index_frame(i: int, w: int, h: int) -> np.ndarray:
    """A frame whose top band encodes ``i`` in binary blocks; the rest is a moving gradient."""
    yy, xx = np.mgrid[0:h, 0:w]
    f = np.stack([(xx * 3 + i * 7) % 256, (yy * 5 + i * 11) % 256, (xx + yy + i * 13) % 256], -1).astype(np.uint8)
    bw = w // BITS
    for b in range(BITS):
        f[: h // 3, b * bw:(b + 1) * bw] = 255 if (i >> b) & 1 else 0
    return f


def decode_index(frame: np.ndarray) -> int:
    """Inverse of index_frame, read from block centres."""
    h, w = frame.shape[:2]
    bw = w // BITS
    return sum(1 << b for b in range(BITS) if frame[h // 6, b * bw + bw // 2].mean() > 128)


def make_clip(path, n=20, w=64, h=48, fps=Fraction(30), *, audio=True, gop=None, frame=index_frame,
              colorspace=None, matrix="ITU601", sample_rate=44100) -> Path:
    """An H.264 clip (plus an AAC 440 Hz sine track) written directly with PyAV, independent of mcflow.

    ``colorspace=None`` leaves the stream untagged; ``matrix`` is the RGB->YUV matrix actually used.
    """
    path = Path(path)
    c = av.open(str(path), "w")
    v = c.add_stream("libx264", rate=fps)
    v.width, v.height, v.pix_fmt = w, h, "yuv420p"
    opts = {"preset": "ultrafast" if gop is None else "fast", "crf": "16"}
    if gop is not None:
        opts |= {"g": str(gop), "keyint_min": str(gop), "sc_threshold": "0", "bf": "2"}
    v.options = opts
    if colorspace is not None:
        v.codec_context.colorspace, v.codec_context.color_range = colorspace, 1
    if audio:
        a = c.add_stream("aac", rate=sample_rate)
        a.layout = "mono"
    encode_into(c, v, (stamped(av.VideoFrame.from_ndarray(frame(i, w, h), format="rgb24").reformat(
        format="yuv420p", src_colorspace=matrix, dst_colorspace=matrix, src_color_range=2, dst_color_range=1),
        i, 1 / Fraction(fps)) for i in range(n)))
    if audio:
        t = np.arange(int(n / fps * sample_rate)) / sample_rate
        snd = (0.3 * np.sin(2 * np.pi * 440 * t)).astype(np.float32)
        encode_into(c, a, (stamped(mono(snd[None, k:k + 1024], sample_rate), k, Fraction(1, sample_rate))
                           for k in range(0, len(snd), 1024)))
    c.close()
    return path


def audio_packets(path) -> tuple[str, int, list[bytes], float, float]:
    """First audio stream: codec name, sample rate, packet payloads, time span (s) and audio start
    minus video start (s)."""
    with av.open(str(path)) as c:
        s = c.streams.audio[0]
        pkts = [p for p in c.demux(s) if p.size]
        start = min(float(p.pts * p.time_base) for p in pkts)
        end = max(float((p.pts + (p.duration or 0)) * p.time_base) for p in pkts)
    with av.open(str(path)) as c:
        vs = c.streams.video[0]
        vstart = min(float(p.pts * p.time_base) for p in c.demux(vs) if p.size)
    return s.codec_context.name, s.sample_rate, [bytes(p) for p in pkts], end - start, start - vstart


@pytest.fixture
def source_mp4() -> Path:
    p = DATA / "pingpong_bounce" / "source.mp4"
    if not p.is_file():
        pytest.fail(f"test data missing: {p}")
    return p


def encode_into(container, stream, frames) -> None:
    """Encode PyAV frames (video or audio) into ``stream`` of ``container``, then flush the encoder."""
    for f in frames:
        for p in stream.encode(f):
            container.mux(p)
    for p in stream.encode():
        container.mux(p)


def stamped(frame, pts: int, time_base: Fraction):
    """``frame`` (a PyAV video or audio frame) with its timestamp set."""
    frame.pts, frame.time_base = pts, time_base
    return frame


def mono(samples, rate: int):
    af = av.AudioFrame.from_ndarray(np.ascontiguousarray(samples, np.float32), format="fltp", layout="mono")
    af.sample_rate = rate
    return af
