"""VideoReader / VideoWriter: counts, rates, colour, odd sizes, audio, exact indexing, determinism."""
import random
from fractions import Fraction

import av
import numpy as np
import pytest

from tests.io.conftest import (audio_packets, decode_index, index_frame, make_clip, patch_centres, patch_frame)
from mcflow.io import VideoInfo, VideoReader, VideoWriter, open_frames, write_video


def _write(path, frames, fps=Fraction(30), **kw):
    h, w = frames[0].shape[:2]
    with VideoWriter(path, w, h, fps, **kw) as vw:
        for f in frames:
            vw.write(f)
    return path


@pytest.mark.parametrize("suffix,fps,time_base,expect_tb", [
    (".mp4", Fraction(30), None, Fraction(1, 90000)),
    (".mp4", Fraction(30000, 1001), Fraction(1001, 30000), Fraction(1, 30000)),
    (".mov", Fraction(25), Fraction(1, 15360), Fraction(1, 15360)),
    (".mkv", Fraction(24000, 1001), None, Fraction(1, 1000)),  # Matroska always stores milliseconds
])
def test_roundtrip_keeps_count_rate_time_base(tmp_path, suffix, fps, time_base, expect_tb):
    frames = [index_frame(i, 96, 64) for i in range(17)]
    out = _write(tmp_path / f"clip{suffix}", frames, fps, time_base=time_base)
    with VideoReader(out) as r:
        assert (r.info.width, r.info.height, r.info.frames, len(r)) == (96, 64, 17, 17)
        assert r.info.fps == fps
        assert r.info.time_base == expect_tb
        assert r.info.audio is None
        assert [decode_index(f) for f in r] == list(range(17))
    with av.open(str(out)) as c:
        s = c.streams.video[0]
        pts = sorted(p.pts for p in c.demux(s) if p.size)
        expect = [round(i / fps / s.time_base) for i in range(17)]
        # Matroska rounds to whole milliseconds: within half a tick.
        assert np.abs(np.array(pts) - np.array(expect)).max() <= (1 if suffix == ".mkv" else 0)
        cc = s.codec_context
        assert (cc.colorspace, cc.color_primaries, cc.color_trc, cc.color_range) == (1, 1, 1, 1)  # BT.709, tv range


@pytest.mark.parametrize("suffix", [".mp4", ".mov", ".mkv"])
def test_known_colour_within_two_levels(tmp_path, suffix):
    w, h = 120, 64
    out = _write(tmp_path / f"patches{suffix}", [patch_frame(w, h)] * 5)
    with VideoReader(out) as r:
        for t in (0, 4):
            f = r[t].astype(int)
            for (x, y), c in zip(patch_centres(w, h), [(200, 30, 90), (20, 200, 120), (128, 128, 128)]):
                assert np.abs(f[y, x] - c).max() <= 2, (t, c, f[y, x])


@pytest.mark.parametrize("w,h,matrix", [(96, 64, "ITU601"), (1280, 720, "ITU709")])
def test_untagged_stream_uses_player_default_matrix(tmp_path, w, h, matrix):
    # Untagged: BT.709 from 720 lines up, BT.601 below. Written with the matching matrix, colours hold.
    src = make_clip(tmp_path / "untagged.mp4", n=2, w=w, h=h, audio=False, matrix=matrix,
                    frame=lambda i, w, h: patch_frame(w, h))
    with av.open(str(src)) as c:
        assert c.streams.video[0].codec_context.colorspace == 2  # unspecified
    with VideoReader(src) as r:
        f = r[1].astype(int)
        for (x, y), c in zip(patch_centres(w, h), [(200, 30, 90), (20, 200, 120), (128, 128, 128)]):
            assert np.abs(f[y, x] - c).max() <= 2, (c, f[y, x])


def test_odd_frame_size_survives(tmp_path):
    w, h = 321, 241
    frames = [index_frame(i, w, h) for i in range(6)]
    for f in frames:
        # The last columns and rows must come back, not the padding. Four wide, so that 4:2:0
        # chroma (which blends neighbouring pixels) sees one colour there.
        f[:, -4:] = (250, 10, 10)
        f[-4:, :] = (10, 10, 250)
    out = _write(tmp_path / "odd.mp4", frames)
    with av.open(str(out)) as c:
        cc = c.streams.video[0].codec_context
        assert (cc.width, cc.height, cc.pix_fmt) == (321, 241, "yuv444p")  # exact, no padding
        assert "mcflow_size" not in c.metadata
    with VideoReader(out) as r:
        assert (r.info.width, r.info.height) == (w, h)
        for t, f in enumerate(r):
            assert f.shape == (h, w, 3) and f.flags["C_CONTIGUOUS"]
            assert decode_index(f) == t
            assert np.abs(f[h // 2, -1].astype(int) - (250, 10, 10)).max() <= 4
            assert np.abs(f[-1, w // 2].astype(int) - (10, 10, 250)).max() <= 4
            assert np.abs(f.astype(int) - frames[t]).mean() < 6  # lossy H.264 of a sharp pattern


@pytest.mark.parametrize("suffix", [".mp4", ".mkv"])
def test_audio_is_copied_untouched(tmp_path, suffix):
    src = make_clip(tmp_path / "src.mp4", n=20, audio=True)
    with VideoReader(src) as r:
        assert r.info.audio == str(src)
        n = write_video(tmp_path / f"out{suffix}", r, r.info)
    assert n == 20
    codec0, rate0, pk0, span0, lead0 = audio_packets(src)
    codec1, rate1, pk1, span1, lead1 = audio_packets(tmp_path / f"out{suffix}")
    assert (codec1, rate1) == (codec0, rate0) == ("aac", 44100)
    assert len(pk1) == len(pk0) >= 25
    assert pk1 == pk0  # stream copy: the very same payloads
    # Matroska stores milliseconds, so the last packet's duration rounds: within one AAC packet.
    assert abs(span1 - span0) < 1024 / 44100
    assert abs(lead1 - lead0) < 0.002  # audio start relative to video start: A/V sync kept
    with VideoReader(tmp_path / f"out{suffix}") as r:
        assert len(r) == 20


def test_audio_from_file_without_audio_gives_silent_video(tmp_path):
    src = make_clip(tmp_path / "mute.mp4", n=3, audio=False)
    out = _write(tmp_path / "out.mp4", [index_frame(i, 64, 48) for i in range(3)], audio_from=src)
    with av.open(str(out)) as c:
        assert len(c.streams.audio) == 0


def test_random_access_is_exact_and_sequential_never_seeks(tmp_path, monkeypatch):
    # gop=5 with B-frames: several keyframes, reordered pts, seeks that land mid-clip.
    src = make_clip(tmp_path / "gop.mp4", n=40, w=96, h=64, audio=False, gop=5)
    with VideoReader(src) as r:
        assert len(r) == 40
        assert r._keys == list(range(0, 40, 5))
        seeks = []
        real_seek = r._seek
        monkeypatch.setattr(r, "_seek", lambda k: (seeks.append(k), real_seek(k)))
        seq = [f.copy() for f in r]
        assert seeks == []  # frame 0 was decoded when the file was opened; no seek since
        assert [decode_index(f) for f in seq] == list(range(40))
        order = list(range(40))
        random.Random(7).shuffle(order)
        for t in order:
            assert np.array_equal(r[t], seq[t]), t
        seeks.clear()
        r[12]
        r[13], r[14]  # forward within the GOP: decode on
        assert seeks == [10]
        r[33]  # past two keyframes: seek to 30
        r[2]  # backward: seek to 0
        assert seeks == [10, 30, 0]
        with pytest.raises(IndexError, match="frame 40 out of range"):
            r[40]


def test_random_access_on_own_output(tmp_path):
    out = _write(tmp_path / "own.mov", [index_frame(i, 64, 48) for i in range(30)])
    with VideoReader(out) as r:
        seq = [f.copy() for f in r]
        order = list(range(30))
        random.Random(3).shuffle(order)
        assert all(np.array_equal(r[t], seq[t]) for t in order)
        assert [decode_index(f) for f in seq] == list(range(30))


def test_source_clip_random_access_matches_sequential(source_mp4):
    with open_frames(source_mp4) as r:
        assert isinstance(r, VideoReader)
        assert (r.info.width, r.info.height, r.info.frames, r.info.fps) == (640, 480, 157, Fraction(30))
        assert r.info.audio == str(source_mp4)
        assert r._vs.codec_context.thread_type == av.codec.context.ThreadType.AUTO
        seq = [f.copy() for f in r]
    with av.open(str(source_mp4)) as c:
        assert sum(1 for _ in c.decode(video=0)) == 157
    with VideoReader(source_mp4) as r:
        for t in random.Random(11).sample(range(157), 8) + [156, 0]:
            assert np.array_equal(r[t], seq[t]), t
    assert not np.array_equal(seq[20], seq[21])


def test_writing_twice_is_byte_identical(tmp_path):
    src = make_clip(tmp_path / "src.mp4", n=12, audio=True)
    frames = [index_frame(i, 80, 60) for i in range(12)]
    for suffix in (".mp4", ".mkv", ".mov"):
        a = _write(tmp_path / f"a{suffix}", frames, audio_from=src).read_bytes()
        b = _write(tmp_path / f"b{suffix}", frames, audio_from=src).read_bytes()
        assert a == b, suffix
        with av.open(str(tmp_path / f"a{suffix}")) as c:
            tags = {k.lower() for k in c.metadata} | {k.lower() for k in c.streams.video[0].metadata}
            assert "creation_time" not in tags


def test_writer_is_atomic(tmp_path):
    out = tmp_path / "atomic.mp4"
    vw = VideoWriter(out, 64, 48, Fraction(30))
    for i in range(60):  # enough for the encoder to emit packets and the header to be written
        vw.write(index_frame(i, 64, 48))
    assert not out.exists()
    assert len(list(tmp_path.iterdir())) == 1  # the temporary file, next to the target
    vw.close()
    assert [p.name for p in tmp_path.iterdir()] == ["atomic.mp4"]
    with pytest.raises(RuntimeError):
        with VideoWriter(tmp_path / "failed.mp4", 64, 48, Fraction(30)) as vw:
            vw.write(index_frame(0, 64, 48))
            raise RuntimeError("boom")
    assert [p.name for p in tmp_path.iterdir()] == ["atomic.mp4"]


def test_bad_input_errors_name_the_path(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.mp4"):
        VideoReader(tmp_path / "nope.mp4")
    with pytest.raises(FileNotFoundError, match="missing"):
        open_frames(tmp_path / "missing")
    junk = tmp_path / "junk.mp4"
    junk.write_bytes(b"not a video at all" * 10)
    with pytest.raises(ValueError, match="junk.mp4"):
        VideoReader(junk)
    with pytest.raises(ValueError, match=r"\.avi"):
        VideoWriter(tmp_path / "x.avi", 64, 48, Fraction(30))
    with VideoWriter(tmp_path / "x.mp4", 64, 48, Fraction(30)) as vw:
        with pytest.raises(ValueError, match=r"\(48, 64, 3\) uint8"):
            vw.write(np.zeros((48, 64, 4), np.uint8))
        vw.write(np.zeros((48, 64, 3), np.uint8))
    with pytest.raises(ValueError, match="no frames"):
        VideoWriter(tmp_path / "empty.mp4", 64, 48, Fraction(30)).close()
    assert not (tmp_path / "empty.mp4").exists()
    src = make_clip(tmp_path / "c.mp4", n=2, audio=False)
    with pytest.raises(ValueError, match="runs at 30"):
        open_frames(src, fps=25)


def test_video_info_json_roundtrip():
    info = VideoInfo(321, 241, 157, Fraction(30000, 1001), Fraction(1, 90000), audio="a.mp4")
    d = info.to_json()
    assert d["fps"] == "30000/1001" and d["time_base"] == "1/90000"
    assert VideoInfo.from_json(d) == info


def test_colour_edges_do_not_move_through_yuv420(tmp_path):
    """Chroma is sited where H.264 decoders expect it: a red/blue pattern keeps its phase."""
    w, h, period = 128, 32, 16.0
    x = np.arange(w)
    wave = np.sin(2 * np.pi * x / period)
    row = np.stack([128 + 80 * wave, np.full(w, 128.0), 128 - 80 * wave], 1)
    img = np.repeat(row[None], h, 0).round().astype(np.uint8)
    path = tmp_path / "chroma.mp4"
    with VideoWriter(path, w, h, Fraction(30), crf=0) as wr:
        wr.write(img)
        wr.write(img)
    with open_frames(path) as r:
        out = r[0]

    def phase(im):
        d = im[h // 2, :, 0].astype(float) - im[h // 2, :, 2].astype(float)
        return np.angle((d * np.exp(-2j * np.pi * x / period)).sum())

    shift = -(phase(out) - phase(img)) / (2 * np.pi) * period
    assert abs(shift) < 0.1, f"colour moved {shift:.3f} px"
