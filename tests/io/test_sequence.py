"""Image folders, PNG writers, RGBA cue layers (PNG, ProRes 4444, QuickTime RLE) and open_frames."""
from fractions import Fraction

import av
import cv2
import numpy as np
import pytest
from av.video.reformatter import Interpolation

from tests.io.conftest import DATA, index_frame, make_clip
from mcflow.io import (ImageSequenceReader, LayerWriter, PngSequenceWriter, VideoInfo, VideoReader,
                       open_frames, unpremultiply, write_video)

W, H = 63, 40  # odd width on purpose
STRAIGHT = [((199, 100, 50), 128), ((10, 200, 30), 255), ((240, 240, 16), 64), ((0, 0, 0), 0)]


def _layer(t: int) -> np.ndarray:
    """Four vertical bands of known straight colour and alpha, premultiplied; alpha ramps with t."""
    lay = np.zeros((H, W, 4), np.uint8)
    for k, (c, a) in enumerate(STRAIGHT):
        a = max(a - 8 * t, 0) if a else 0
        lay[:, k * W // 4:(k + 1) * W // 4, :3] = np.round(np.array(c) * a / 255).astype(np.uint8)
        lay[:, k * W // 4:(k + 1) * W // 4, 3] = a
    return lay


def _expected(t: int):
    for k, (c, a) in enumerate(STRAIGHT):
        a = max(a - 8 * t, 0) if a else 0
        yield (2 * k + 1) * W // 8, c if a else (0, 0, 0), a


def _read_mov_rgba(path):
    """(codec name, pix_fmt, profile, colorspace, frame rate) and the frames as straight RGBA."""
    with av.open(str(path)) as c:
        s = c.streams.video[0]
        cc = s.codec_context
        meta = (cc.name, cc.pix_fmt, cc.profile, cc.colorspace, s.average_rate)
        out = []
        for f in c.decode(s):
            rgba = f.reformat(format="rgba", src_colorspace="ITU709", dst_colorspace="ITU709",
                              src_color_range=1, dst_color_range=2,
                              interpolation=Interpolation.BILINEAR | Interpolation.ACCURATE_RND
                              | Interpolation.FULL_CHR_H_INT)
            out.append(rgba.to_ndarray())
        return meta, out


def _check_layers(frames, tol_colour, tol_alpha):
    assert len(frames) == 5
    for t, f in enumerate(frames):
        assert f.shape == (H, W, 4)
        for x, c, a in _expected(t):
            got = f[H // 2, x].astype(int)
            assert abs(got[3] - a) <= tol_alpha, (t, x, got, a)
            if a:  # premultiplied 8-bit colour is only known to +-0.5/a, so un-premultiplied to +-127.5/a
                assert np.abs(got[:3] - c).max() <= tol_colour + 127.5 / a, (t, x, got, c)


def test_unpremultiply_numbers():
    lay = np.array([[[100, 50, 25, 128], [10, 200, 30, 255], [7, 9, 3, 0], [60, 60, 60, 30]]], np.uint8)
    out = unpremultiply(lay)
    assert out[0, 0].tolist() == [199, 100, 50, 128]
    assert out[0, 1].tolist() == [10, 200, 30, 255]
    assert out[0, 2].tolist() == [0, 0, 0, 0]  # no coverage: colour dropped
    assert out[0, 3].tolist() == [255, 255, 255, 30]  # invalid premultiplied colour > alpha: clipped
    with pytest.raises(ValueError, match="H, W, 4"):
        unpremultiply(lay[..., :3])


def test_layer_png_folder_alpha_roundtrip(tmp_path):
    with LayerWriter(tmp_path / "cue", W, H) as lw:
        for t in range(5):
            lw.write(_layer(t))
    files = sorted(p.name for p in (tmp_path / "cue").iterdir() if p.suffix == ".png")
    assert files == [f"{i:05d}.png" for i in range(5)]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cue"]  # no temporary folder left beside it
    frames = [cv2.cvtColor(cv2.imread(str(tmp_path / "cue" / n), cv2.IMREAD_UNCHANGED), cv2.COLOR_BGRA2RGBA)
              for n in files]
    _check_layers(frames, tol_colour=2, tol_alpha=0)


@pytest.mark.parametrize("codec,pix_fmt,tol", [("prores_ks", "yuva444p12le", 3), ("qtrle", "argb", 2)])
def test_layer_mov_alpha_roundtrip(tmp_path, codec, pix_fmt, tol):
    out = tmp_path / f"cue_{codec}.mov"
    with LayerWriter(out, W, H, Fraction(24), codec=codec) as lw:
        for t in range(5):
            lw.write(_layer(t))
    (name, fmt, profile, colorspace, rate), frames = _read_mov_rgba(out)
    assert name == ("prores" if codec == "prores_ks" else "qtrle")
    assert fmt == pix_fmt  # ProRes 4444 decodes to 12 bits
    if codec == "prores_ks":
        assert (profile, colorspace) == ("4444", 1)
    assert rate == 24
    _check_layers(frames, tol_colour=tol, tol_alpha=1 if codec == "prores_ks" else 0)
    # determinism: the same layer twice gives the same bytes
    again = tmp_path / f"again_{codec}.mov"
    with LayerWriter(again, W, H, Fraction(24), codec=codec) as lw:
        for t in range(5):
            lw.write(_layer(t))
    assert again.read_bytes() == out.read_bytes()


def test_layer_writer_rejects_bad_input(tmp_path):
    with pytest.raises(ValueError, match=r"\.mp4"):
        LayerWriter(tmp_path / "cue.mp4", W, H)
    with pytest.raises(ValueError, match="prores_ks"):
        LayerWriter(tmp_path / "cue.mov", W, H, codec="h264")
    with pytest.raises(ValueError, match=r"\(40, 63, 4\)"):
        with LayerWriter(tmp_path / "cue.mov", W, H) as lw:
            lw.write(np.zeros((H, W, 3), np.uint8))
    assert list(tmp_path.iterdir()) == []  # aborted: no partial file, no temporary file


def test_davis_folder_reads_in_order():
    folder = DATA / "davis_soccerball" / "frames"
    with pytest.raises(ValueError, match=r"frame rate is unknown .*meta\.json says \"fps\": null.*--set NODE\.fps=30"):
        open_frames(folder)  # DAVIS does not state its rate: no silent 24
    with open_frames(folder, fps=24) as r:
        assert isinstance(r, ImageSequenceReader)
        assert (r.info.width, r.info.height, r.info.frames) == (854, 480, 48)
        assert r.info.fps == 24 and r.info.time_base == Fraction(1, 24) and r.info.audio is None
        f = r[7]
        ref = cv2.cvtColor(cv2.imread(str(folder / "00007.jpg")), cv2.COLOR_BGR2RGB)
        assert f.dtype == np.uint8 and np.array_equal(f, ref)
    with open_frames(folder, fps=Fraction(30000, 1001)) as r:
        assert r.info.fps == Fraction(30000, 1001) and r.info.time_base == Fraction(1001, 30000)


def test_numeric_order_and_skipped_files(tmp_path):
    for i in (10, 2, 1, 9, 8, 7, 6, 5, 4, 3, 11):
        cv2.imwrite(str(tmp_path / f"shot_{i}.png"), np.full((8, 10, 3), i, np.uint8))
    (tmp_path / "notes.txt").write_text("not an image")
    cv2.imwrite(str(tmp_path / ".hidden.png"), np.zeros((8, 10, 3), np.uint8))
    r = ImageSequenceReader(tmp_path, fps=12)
    assert [p.name for p in r.files][:3] == ["shot_1.png", "shot_2.png", "shot_3.png"]
    assert [p.name for p in r.files][-2:] == ["shot_10.png", "shot_11.png"]  # by number, not by text
    assert [int(f[0, 0, 0]) for f in r] == list(range(1, 12))
    with pytest.raises(IndexError):
        r[11]


def test_png_writer_roundtrip_atomic_and_stale_frames(tmp_path):
    out = tmp_path / "seq"
    frames = [index_frame(i, 33, 21) for i in range(6)]
    with PngSequenceWriter(out) as w:
        for f in frames:
            w.write(f)
    with ImageSequenceReader(out, fps=30) as r:
        assert len(r) == 6 and all(np.array_equal(r[t], frames[t]) for t in range(6))
    # A shorter rerun over mcflow's own frames leaves no stale frames behind and no temporary files.
    info = VideoInfo(33, 21, 3, Fraction(25), Fraction(1, 25))
    assert write_video(out, frames[:3], info) == 3
    assert sorted(p.name for p in out.iterdir()) == [".mcflow-frames.json", "00000.png", "00001.png", "00002.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["seq"]
    with ImageSequenceReader(out) as r:
        assert r.info.fps == 25 and r.fps_from == out / ".mcflow-frames.json"  # the rate it was written at
    with pytest.raises(ValueError, match=r"\(21, 33, 3\|4\)|expected"):
        with PngSequenceWriter(tmp_path / "bad", width=33, height=21) as w:
            w.write(frames[0])
            w.write(np.zeros((21, 34, 3), np.uint8))
    assert not (tmp_path / "bad").exists()  # aborted: its files and the folder it made are gone


def test_write_video_from_folder_to_mp4(tmp_path):
    folder = tmp_path / "in"
    frames = [index_frame(i, 48, 32) for i in range(8)]
    with PngSequenceWriter(folder) as w:
        for f in frames:
            w.write(f)
    with open_frames(folder, fps=12) as r:
        n = write_video(tmp_path / "out.mp4", r, r.info)
    assert n == 8
    with VideoReader(tmp_path / "out.mp4") as v:
        assert (v.info.frames, v.info.fps, v.info.width, v.info.height) == (8, 12, 48, 32)
        assert np.abs(v[3].astype(int) - frames[3]).mean() < 6
    with pytest.raises(ValueError, match=r"\.gif"):
        write_video(tmp_path / "out.gif", frames, VideoInfo(48, 32, 8, Fraction(12), Fraction(1, 12)))


def test_errors_name_the_path(tmp_path):
    empty = tmp_path / "empty_folder"
    empty.mkdir()
    (empty / "readme.txt").write_text("no images here")
    with pytest.raises(ValueError, match="empty_folder.*no images"):
        open_frames(empty)
    with pytest.raises(FileNotFoundError, match="no_such_clip"):
        open_frames(tmp_path / "no_such_clip")
    broken = tmp_path / "broken"
    broken.mkdir()
    cv2.imwrite(str(broken / "0.png"), np.zeros((8, 8, 3), np.uint8))
    (broken / "1.png").write_bytes(b"garbage")
    cv2.imwrite(str(broken / "2.png"), np.zeros((9, 8, 3), np.uint8))
    r = ImageSequenceReader(broken, fps=24)
    with pytest.raises(ValueError, match=r"1\.png: not a readable image"):
        r[1]
    with pytest.raises(ValueError, match=r"2\.png: size 8x9 differs"):
        r[2]
    afile = make_clip(tmp_path / "clip.mp4", n=2, audio=False)
    with pytest.raises(ValueError, match="not a folder"):
        PngSequenceWriter(afile)
