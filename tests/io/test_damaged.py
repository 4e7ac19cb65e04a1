"""Cut and damaged videos, variable frame rates: said with numbers, never a hang, never a crash."""
import time
from fractions import Fraction

import av
import numpy as np
import pytest

from mcflow.io import VideoReader, VideoWriter, open_frames, write_video
from tests.io import badmedia
from tests.io.conftest import DATA, decode_index, index_frame, make_clip


def test_faststart_mp4_cut_short_warns_with_the_numbers(tmp_path, capsys):
    src = badmedia.faststart_cut_short(tmp_path)
    with av.open(str(src)) as c:
        assert c.streams.video[0].frames == 40   # its index, at the front, still lists them all
    with VideoReader(src) as r:
        assert len(r) == 13
        assert r.warnings == [f"{src} is truncated or damaged: only 13 of 40 frames can be read"]
        assert [decode_index(f) for f in r] == list(range(13))   # the partial 14th packet is left out
        assert decode_index(r[12]) == 12 and decode_index(r[3]) == 3
    assert capsys.readouterr().err.count("only 13 of 40 frames") == 1


def test_matroska_cut_short_warns_from_its_duration(tmp_path):
    src = badmedia.mkv_cut_short(tmp_path)
    with VideoReader(src, quiet=True) as r:
        n = len(r)
        assert 5 < n < 30
        assert r.warnings == [f"{src} is truncated or damaged: only {n} of about 40 frames can be read"]
        assert [decode_index(f) for f in r] == list(range(n))


def test_mp4_cut_before_its_index_is_a_clear_error(tmp_path):
    src = badmedia.cut_index_at_end(tmp_path)
    with pytest.raises(ValueError, match=r"cut\.mp4: not a readable video file: it has no index \(no 'moov' box\)"):
        VideoReader(src)


def test_frames_that_cannot_be_decoded_are_errors_and_the_rest_reads(tmp_path):
    src = badmedia.damaged_mid_file(tmp_path)   # frames 15 and 16 are noise; keyframes every 10
    with VideoReader(src) as r:
        assert len(r) == 40 and r.warnings == []
        assert [decode_index(r[t]) for t in range(15)] == list(range(15))
        t0 = time.perf_counter()
        with pytest.raises(ValueError, match=r"frame 15 cannot be decoded: the file is damaged there \(.+\); repair"):
            r[15]
        assert decode_index(r[25]) == 25 and decode_index(r[20]) == 20   # past the next keyframe all is well
        with pytest.raises(ValueError, match="frame 16 cannot be decoded"):
            r[16]
        assert time.perf_counter() - t0 < 5


def test_a_missing_frame_late_in_a_long_clip_fails_fast(tmp_path):
    """The damaged frame is found once, not by decoding again from every earlier keyframe."""
    src = badmedia.h264(tmp_path / "long.mp4", n=600, w=32, h=32, gop=10, faststart=True)
    b = bytearray(src.read_bytes())
    _, pos, size = sorted(badmedia.packets(src))[585]
    b[pos + 4:pos + size] = bytes(size - 4)
    src.write_bytes(bytes(b))
    with VideoReader(src, quiet=True) as r:
        r[584]
        decoded = []
        real = r._decoded

        def counting():
            for f in real():
                decoded.append(f)
                yield f
        r._decoded = counting
        with pytest.raises(ValueError, match="frame 585 cannot be decoded"):
            r[585]
        assert len(decoded) < 40, len(decoded)


def _noise_from(src, first_packet: int, keep: int):
    """Noise over every packet from ``first_packet`` on, keeping its first ``keep`` bytes (length
    and NAL header: the packets still look like frames, keyframes included)."""
    b = bytearray(src.read_bytes())
    rng = np.random.default_rng(0)
    for _, pos, size in sorted(badmedia.packets(src))[first_packet:]:
        b[pos + keep:pos + size] = rng.integers(0, 256, size - keep, dtype=np.uint8).tobytes()
    src.write_bytes(bytes(b))
    return src


def test_a_clip_undecodable_from_some_point_on_fails_after_few_seeks(tmp_path):
    src = badmedia.h264(tmp_path / "long.mp4", n=600, w=32, h=32, gop=10, faststart=True)
    with VideoReader(_noise_from(src, 300, keep=8), quiet=True) as r:
        assert decode_index(r[299]) == 299 % 64   # six index bits
        seeks = []
        real = r._seek
        r._seek = lambda k: (seeks.append(k), real(k))
        with pytest.raises(ValueError, match="frame 500 cannot be decoded: the file is damaged there"):
            r[500]
        assert len(seeks) <= 3, seeks   # not one seek per keyframe back to the damage


def test_frames_decoded_with_concealed_errors_are_a_warning(tmp_path, capsys):
    src = badmedia.h264(tmp_path / "long.mp4", n=80, w=32, h=32, gop=10, faststart=True)
    with VideoReader(_noise_from(src, 40, keep=12)) as r:
        assert capsys.readouterr().err == ""
        frames = []
        for t in range(40, 80):
            try:
                frames.append(r[t])
            except ValueError as e:
                assert "cannot be decoded: the file is damaged there" in str(e)
        assert frames, "the decoder conceals this damage"
    err = capsys.readouterr().err
    assert err.count("mcflow: warning:") == 1 and "is damaged; it was decoded with its errors concealed" in err


def test_variable_frame_rate_is_read_at_its_average_with_a_warning(tmp_path):
    src = badmedia.variable_rate(tmp_path)
    with VideoReader(src, quiet=True) as r:
        assert r.info.fps == 25 and len(r) == 26
        assert r.warnings == [f"{src} has a variable frame rate (frames 33.0 to 67.0 ms apart); it is read at a "
                              f"constant 25 fps (its average), so outputs have even frame timing"]
        write_video(tmp_path / "out.mp4", r, r.info)
    with VideoReader(tmp_path / "out.mp4") as r:
        assert r.info.fps == 25 and r.warnings == []


@pytest.mark.parametrize("suffix,fps", [(".mkv", Fraction(30000, 1001)), (".mkv", Fraction(60)), (".mp4", Fraction(24)),
                                        (".mov", Fraction(25))])
def test_good_files_raise_no_warning(tmp_path, suffix, fps):
    frames = [index_frame(i, 64, 48) for i in range(50)]
    out = tmp_path / f"good{suffix}"
    with VideoWriter(out, 64, 48, fps, audio_from=make_clip(tmp_path / "a.mp4", n=50)) as w:
        for f in frames:
            w.write(f)
    with VideoReader(out) as r:
        assert r.warnings == [] and len(r) == 50 and r.info.fps == fps


def test_camera_style_clips_raise_no_warning(tmp_path):
    for src in (make_clip(tmp_path / "gop.mp4", n=40, gop=5), make_clip(tmp_path / "plain.mp4", n=7, audio=False),
                DATA / "pingpong_bounce" / "source.mp4"):
        with open_frames(src) as r:
            assert r.warnings == [], (src, r.warnings)


def test_one_frame_clip(tmp_path):
    out = tmp_path / "one.mp4"
    with VideoWriter(out, 33, 21, Fraction(30)) as w:
        w.write(index_frame(5, 33, 21))
    with VideoReader(out) as r:
        assert len(r) == 1 and r.warnings == [] and r.info.fps == 30
        assert np.abs(r[0].astype(int) - index_frame(5, 33, 21)).mean() < 6
