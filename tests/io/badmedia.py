"""A corpus of bad (and awkward but valid) videos and frame folders, generated on the spot.

Each maker takes a folder and returns the source path it made there (a file or a folder). The
clips are written with raw PyAV, independent of mcflow's writer; damage is done to the bytes
afterwards, the way files get damaged: cut short, overwritten, mislabelled.
"""
from __future__ import annotations

import json
import struct
import zlib
from fractions import Fraction
from pathlib import Path

import av
import cv2
import numpy as np

from tests.io.conftest import encode_into, index_frame, mono, stamped

W, H = 64, 48


def h264(path: Path, n: int = 40, *, w: int = W, h: int = H, fps=30, faststart: bool = False, gop: int = 10,
         rotation: float | None = None, matrix: list[int] | None = None, pts=None, audio: bool = False) -> Path:
    """An H.264 clip of ``index_frame`` frames; ``pts`` (milliseconds) gives each frame's time (VFR)."""
    opts = {"movflags": "+faststart"} if faststart and path.suffix in (".mp4", ".mov") else {}
    c = av.open(str(path), "w", options=opts)
    s = c.add_stream("libx264", rate=fps)
    s.width, s.height, s.pix_fmt = w, h, "yuv420p"
    s.options = {"preset": "ultrafast", "g": str(gop)}
    if rotation is not None:
        s.set_display_rotation(rotation)
    if matrix is not None:
        s.set_display_matrix(matrix)
    tb = Fraction(1, 1000) if pts is not None else 1 / Fraction(fps)
    s.time_base = tb
    if audio:
        a = c.add_stream("aac", rate=44100)
        a.layout = "mono"
    encode_into(c, s, (stamped(av.VideoFrame.from_ndarray(index_frame(i, w, h), format="rgb24").reformat(
        format="yuv420p"), pts[i] if pts is not None else i, tb) for i in range(n)))
    if audio:
        encode_into(c, a, (stamped(mono(np.zeros((1, 1024)), 44100), k * 1024, Fraction(1, 44100))
                           for k in range(int(n / fps * 44100) // 1024)))
    c.close()
    return path


def packets(path: Path) -> list[tuple[int, int, int]]:
    """(pts, file offset, size) of the video packets, in file order."""
    with av.open(str(path)) as c:
        return [(p.pts, p.pos, p.size) for p in c.demux(video=0) if p.size]


def cut(path: Path, keep: float) -> Path:
    data = path.read_bytes()
    path.write_bytes(data[:int(len(data) * keep)])
    return path


def png_bytes(img: np.ndarray) -> bytes:
    ok, buf = cv2.imencode(".png", cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    assert ok
    return buf.tobytes()


def png_declaring(width: int, height: int) -> bytes:
    """A well-formed PNG (valid CRCs) whose header declares ``width`` x ``height``."""
    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\0" * 64))
            + chunk(b"IEND", b""))


def frame_folder(folder: Path, numbers=range(10), *, name="{:05d}.png", fps=30, size=(W, H)) -> Path:
    """PNG frames ``index_frame(n)`` under the given numbers, with ``meta.json`` giving ``fps``
    (None: no meta.json)."""
    folder.mkdir(parents=True, exist_ok=True)
    for n in numbers:
        (folder / name.format(n)).write_bytes(png_bytes(index_frame(n, *size)))
    if fps is not None:
        (folder / "meta.json").write_text(json.dumps({"fps": fps}))
    return folder


# --------------------------------------------------------------------------- the corpus
def empty_file(d: Path) -> Path:
    p = d / "empty.mp4"
    p.write_bytes(b"")
    return p


def random_bytes(d: Path) -> Path:
    p = d / "random.mp4"
    p.write_bytes(np.random.default_rng(1).integers(0, 256, 65536, dtype=np.uint8).tobytes())
    return p


def text_file(d: Path) -> Path:
    p = d / "notes.mp4"
    p.write_text("This is not a video, just a note someone saved with the wrong name.\n" * 20)
    return p


def audio_only(d: Path) -> Path:
    p = d / "sound.mp4"
    c = av.open(str(p), "w")
    a = c.add_stream("aac", rate=44100)
    a.layout = "mono"
    encode_into(c, a, (stamped(mono(np.zeros((1, 1024)), 44100), k * 1024, Fraction(1, 44100)) for k in range(20)))
    c.close()
    return p


def cut_index_at_end(d: Path) -> Path:
    return cut(h264(d / "cut.mp4"), 0.6)


def faststart_cut_to_header(d: Path) -> Path:
    """A faststart mp4 cut right after its index: the container lists 40 frames, none is there."""
    p = h264(d / "header_only.mp4", faststart=True)
    first = min(pos for _, pos, _ in packets(p))
    p.write_bytes(p.read_bytes()[:first + 4])
    return p


def damaged_mid_file(d: Path) -> Path:
    """Frames 15-16 overwritten with noise, in the middle of an otherwise good file."""
    p = h264(d / "damaged.mp4", faststart=True)
    b = bytearray(p.read_bytes())
    rng = np.random.default_rng(0)
    for _, pos, size in sorted(packets(p))[15:17]:
        b[pos + 4:pos + size] = rng.integers(0, 256, size - 4, dtype=np.uint8).tobytes()
    p.write_bytes(bytes(b))
    return p


def odd_display_matrix(d: Path) -> Path:
    """A display matrix asking for a 30 degree turn: not something frames can be turned by exactly."""
    c, s = np.cos(np.deg2rad(30)), np.sin(np.deg2rad(30))
    fx = [round(v * 65536) for v in (c, s, -s, c)]   # 16.16 fixed point, FFmpeg's layout
    return h264(d / "tilted.mp4", n=5, matrix=[fx[0], fx[1], 0, fx[2], fx[3], 0, 0, 0, 1 << 30])


def _patch_stsd_size(path: Path, w: int, h: int) -> Path:
    b = bytearray(path.read_bytes())
    i = b.find(b"stsd") + 16   # after version/flags, entry count and the entry's size: its type
    assert i > 16 and b[i:i + 4] == b"mp4v", bytes(b[i:i + 4])
    b[i + 28:i + 32] = struct.pack(">HH", w, h)   # VisualSampleEntry: width, height after 24 bytes
    path.write_bytes(bytes(b))
    return path


def _mjpeg_mp4(path: Path) -> Path:
    c = av.open(str(path), "w")
    s = c.add_stream("mjpeg", rate=30)
    s.width, s.height, s.pix_fmt = W, H, "yuvj420p"
    encode_into(c, s, (stamped(av.VideoFrame.from_ndarray(index_frame(i, W, H), format="rgb24").reformat(
        format="yuvj420p"), i, Fraction(1, 30)) for i in range(3)))
    c.close()
    return path


def absurd_size(d: Path) -> Path:
    """An uncompressed AVI whose headers declare 20000x12000 pixels (240 Mpx) for 64x48 frames."""
    p = d / "huge.avi"
    c = av.open(str(p), "w")
    s = c.add_stream("rawvideo", rate=30)
    s.width, s.height, s.pix_fmt = W, H, "bgr24"
    encode_into(c, s, (stamped(av.VideoFrame.from_ndarray(index_frame(i, W, H)[..., ::-1].copy(), format="bgr24"),
                               i, Fraction(1, 30)) for i in range(2)))
    c.close()
    b = bytearray(p.read_bytes())
    for tag, offset, sign in ((b"avih", 40, 1), (b"strf", 12, -1)):   # dwWidth/dwHeight; biWidth/biHeight (top-down)
        i = b.find(tag)
        b[i + offset:i + offset + 8] = struct.pack("<ii", 20000, 12000 * sign)
    p.write_bytes(bytes(b))
    return p


def zero_size(d: Path) -> Path:
    """An MJPEG mp4 declaring 0x0, in its sample description and in each frame's header."""
    p = _patch_stsd_size(_mjpeg_mp4(d / "zero.mp4"), 0, 0)
    b = bytearray(p.read_bytes())
    i = b.find(b"\xff\xc0")
    while i >= 0:
        b[i + 5:i + 9] = b"\0\0\0\0"   # SOF0: length(2) precision(1) height(2) width(2)
        i = b.find(b"\xff\xc0", i + 2)
    p.write_bytes(bytes(b))
    return p


def no_images(d: Path) -> Path:
    f = d / "frames"
    f.mkdir()
    (f / "readme.txt").write_text("frames go here")
    return f


def empty_folder(d: Path) -> Path:
    f = d / "frames"
    f.mkdir()
    return f


def folder_named_mp4(d: Path) -> Path:
    f = d / "x.mp4"
    f.mkdir()
    return f


def corrupt_png_among_good(d: Path) -> Path:
    f = frame_folder(d / "frames")
    (f / "00003.png").write_bytes((f / "00003.png").read_bytes()[:60])   # cut short
    return f


def zero_byte_png(d: Path) -> Path:
    f = frame_folder(d / "frames")
    (f / "00002.png").write_bytes(b"")
    return f


def mixed_sizes(d: Path) -> Path:
    f = frame_folder(d / "frames")
    (f / "00004.png").write_bytes(png_bytes(index_frame(4, W + 2, H)))
    return f


def gaps(d: Path) -> Path:
    return frame_folder(d / "frames", [0, 1, 2, 3, 4, 8, 9])


def mixed_names(d: Path) -> Path:
    f = frame_folder(d / "frames", range(5))
    (f / "cover.jpg").write_bytes(png_bytes(index_frame(0, W, H)))
    return f


def duplicate_numbers(d: Path) -> Path:
    f = frame_folder(d / "frames", range(3), name="{}.png")
    (f / "01.png").write_bytes(png_bytes(index_frame(1, W, H)))
    return f


def no_fps(d: Path) -> Path:
    return frame_folder(d / "frames", range(3), fps=None)


def fps_null(d: Path) -> Path:
    f = frame_folder(d / "clip" / "frames", range(3), fps=None)
    (d / "clip" / "meta.json").write_text(json.dumps({"name": "clip", "fps": None}))
    return f


def meta_not_json(d: Path) -> Path:
    f = frame_folder(d / "frames", range(3), fps=None)
    (f / "meta.json").write_text("{fps: 30,")
    return f


def absurd_png(d: Path) -> Path:
    f = frame_folder(d / "frames", range(3))
    (f / "00000.png").write_bytes(png_declaring(100000, 100000))
    return f


# Inputs that must fail: (maker, words the one error line must hold).
ERRORS = {
    "empty_file": (empty_file, ["empty.mp4", "empty (0 bytes)"]),
    "random_bytes": (random_bytes, ["random.mp4", "not a readable video file"]),
    "text_file": (text_file, ["notes.mp4", "not a readable video file"]),
    "audio_only": (audio_only, ["sound.mp4", "no video stream", "only audio"]),
    "cut_index_at_end": (cut_index_at_end, ["cut.mp4", "no index", "cut short"]),
    "faststart_cut_to_header": (faststart_cut_to_header, ["header_only.mp4", "none of the 40 frames", "cut short"]),
    "damaged_mid_file": (damaged_mid_file, ["damaged.mp4", "frame 15 cannot be decoded", "damaged"]),
    "odd_display_matrix": (odd_display_matrix, ["tilted.mp4", "30° clockwise turn", "quarter turns"]),
    "absurd_size": (absurd_size, ["huge.avi", "20000x12000", "beyond any real camera"]),
    "zero_size": (zero_size, ["zero.mp4", "0x0"]),
    "no_images": (no_images, ["frames", "no images"]),
    "empty_folder": (empty_folder, ["frames", "no images"]),
    "folder_named_mp4": (folder_named_mp4, ["x.mp4", "no images", "named like a video"]),
    "corrupt_png_among_good": (corrupt_png_among_good, ["00003.png", "not a readable image"]),
    "zero_byte_png": (zero_byte_png, ["00002.png", "empty (0 bytes)"]),
    "mixed_sizes": (mixed_sizes, ["00004.png", "66x48", "64x48"]),
    "gaps": (gaps, ["frames 5-7 are missing", "allow_gaps"]),
    "mixed_names": (mixed_names, ["cover.jpg", "not all numbered the same way"]),
    "duplicate_numbers": (duplicate_numbers, ["frame number 1", "01.png", "1.png"]),
    "no_fps": (no_fps, ["no frame rate", "--set NODE.fps=30"]),
    "fps_null": (fps_null, ["frame rate is unknown", "\"fps\": null", "--set NODE.fps=30"]),
    "meta_not_json": (meta_not_json, ["meta.json", "not valid JSON"]),
    "absurd_png": (absurd_png, ["00000.png", "100000x100000"]),
}


def faststart_cut_short(d: Path) -> Path:
    """A faststart mp4 (index first) cut short: the index lists 40 frames, the data holds fewer."""
    p = h264(d / "short.mp4", faststart=True)
    pk = sorted(packets(p), key=lambda x: x[1])
    end = pk[13][1] + pk[13][2] // 2   # the file stops inside frame 13's data
    p.write_bytes(p.read_bytes()[:end])
    return p


def mkv_cut_short(d: Path) -> Path:
    return cut(h264(d / "short.mkv"), 0.4)


def one_frame_folder(d: Path) -> Path:
    return frame_folder(d / "frames", [7])


def gaps_allowed(d: Path) -> Path:
    return gaps(d)


def rotated_phone_clip(d: Path) -> Path:
    return h264(d / "phone.mp4", n=6, rotation=-90)


def variable_rate(d: Path) -> Path:
    """Frames 1/30 s apart, then 2/30 s for five frames: 25 steps over exactly 1 s (25 fps average)."""
    steps = [33] * 10 + [66] * 5 + [33] * 10
    return h264(d / "vfr.mkv", n=26, pts=np.concatenate([[0], np.cumsum(steps)]).tolist())


# Inputs that work, with a warning: (maker, read_video params, frames out, (width, height) out, warning words).
WARNINGS = {
    "faststart_cut_short": (faststart_cut_short, {}, 13, (W, H),
                            ["short.mp4 is truncated or damaged", "only 13 of 40 frames can be read"]),
    "mkv_cut_short": (mkv_cut_short, {}, None, (W, H), ["short.mkv is truncated or damaged", "of about 40 frames"]),
    "gaps_allowed": (gaps_allowed, {"allow_gaps": True}, 7, (W, H), ["frames 5-7 are missing", "joined up"]),
    "rotated_phone_clip": (rotated_phone_clip, {}, 6, (H, W), ["phone.mp4: rotated 90° clockwise to upright"]),
    "variable_rate": (variable_rate, {}, 26, (W, H), ["vfr.mkv has a variable frame rate", "frames 33.0 to 67.0 ms",
                                                     "constant 25 fps"]),
}

# Awkward but valid: no warning at all.
VALID = {
    "one_frame_folder": (one_frame_folder, {}, 1, (W, H)),
}
