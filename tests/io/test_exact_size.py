"""Odd frame sizes are written exactly (yuv444p), so any decoder sees the true size; old padded files still read."""
from fractions import Fraction

import av
import numpy as np
import pytest
from av.video.reformatter import Interpolation

from mcflow.io import VideoReader, VideoWriter
from mcflow.io.yuv import rgb_to_yuv444
from tests.io.conftest import PATCHES, encode_into, patch_centres, patch_frame, stamped

READ = Interpolation.BILINEAR | Interpolation.ACCURATE_RND | Interpolation.FULL_CHR_H_INT


def _write(path, frames, **kw):
    h, w = frames[0].shape[:2]
    with VideoWriter(path, w, h, Fraction(30), **kw) as vw:
        for f in frames:
            vw.write(f)
    return path


def _plain_decode(path):
    """Frames as a player decodes them: plain PyAV, BT.709 limited range as tagged; no mcflow code."""
    with av.open(str(path)) as c:
        s = c.streams.video[0]
        fmt = s.codec_context.pix_fmt
        frames = [f.reformat(format="rgb24", src_colorspace="ITU709", dst_colorspace="ITU709", src_color_range=1,
                             dst_color_range=2, interpolation=READ).to_ndarray() for f in c.decode(video=0)]
    return fmt, frames


def _palette_pattern(w, h, seed=0):
    """Every pixel its own colour from a saturated palette: 4:2:0 could not keep this."""
    rng = np.random.default_rng(seed)
    palette = np.array([(230, 20, 20), (20, 220, 40), (30, 40, 230), (240, 240, 30), (128, 128, 128), (20, 20, 20)])
    return palette[rng.integers(0, len(palette), (h, w))].astype(np.uint8)


def test_bt709_444_numbers():
    rgb = np.array([[[255, 255, 255], [0, 0, 0], [255, 0, 0], [0, 0, 255]]], np.uint8)
    yuv = rgb_to_yuv444(rgb)
    assert yuv.shape == (3, 1, 4)
    # Y = 16 + 219 Ey, Cb = 128 + 224 (B - Ey) / 1.8556, Cr = 128 + 224 (R - Ey) / 1.5748
    assert yuv[:, 0, 0].tolist() == [235, 128, 128]
    assert yuv[:, 0, 1].tolist() == [16, 128, 128]
    assert yuv[:, 0, 2].tolist() == [round(16 + 219 * 0.2126), round(128 - 224 * 0.2126 / 1.8556), 240]
    assert yuv[:, 0, 3].tolist() == [round(16 + 219 * 0.0722), 240, round(128 - 224 * 0.0722 / 1.5748)]


@pytest.mark.parametrize("w,h", [(321, 241), (1, 1), (1, 3), (3, 1), (5, 7), (2, 3), (63, 40)])
def test_odd_sizes_decode_exactly_in_any_decoder(tmp_path, w, h):
    frames = [_palette_pattern(w, h, seed=t) for t in range(3)]
    out = _write(tmp_path / "odd.mp4", frames, crf=0)   # lossless: the only error left is YUV rounding
    fmt, got = _plain_decode(out)
    assert fmt == "yuv444p"
    assert len(got) == 3
    for f, ref in zip(got, frames):
        assert f.shape == (h, w, 3)
        assert np.abs(f.astype(int) - ref).max() <= 2, np.abs(f.astype(int) - ref).max()
    with av.open(str(out)) as c:
        cc = c.streams.video[0].codec_context
        assert (cc.width, cc.height, cc.profile) == (w, h, "High 4:4:4 Predictive")
        assert "mcflow_size" not in c.metadata   # nothing to crop: the file is the true size
    with VideoReader(out) as r:   # and mcflow's reader agrees
        assert (r.info.width, r.info.height) == (w, h) and np.array_equal(r[1], got[1])


def test_odd_size_flat_colours_at_default_quality(tmp_path):
    w, h = 321, 241
    out = _write(tmp_path / "patches.mp4", [patch_frame(w, h)] * 4)
    _, got = _plain_decode(out)
    for f in got:
        assert f.shape == (h, w, 3)
        for (x, y), c in zip(patch_centres(w, h), PATCHES):
            assert np.abs(f[y, x].astype(int) - c).max() <= 2, (c, f[y, x])
        assert np.abs(f[h // 2, -1].astype(int) - PATCHES[2]).max() <= 2   # the last column is real


def test_even_sizes_stay_420(tmp_path):
    out = _write(tmp_path / "even.mp4", [patch_frame(64, 48)] * 2)
    fmt, got = _plain_decode(out)
    assert fmt == "yuv420p" and got[0].shape == (48, 64, 3)


def test_older_padded_files_are_still_cropped(tmp_path):
    """mcflow < 0.2 padded 321x241 to 322x242 and stored the true size as ``mcflow_size``."""
    path = tmp_path / "old.mp4"
    c = av.open(str(path), "w", options={"movflags": "use_metadata_tags"})
    c.metadata["mcflow_size"] = "321x241"
    s = c.add_stream("libx264", rate=30)
    s.width, s.height, s.pix_fmt = 322, 242, "yuv420p"
    img = np.pad(patch_frame(321, 241), ((0, 1), (0, 1), (0, 0)), mode="edge")
    encode_into(c, s, (stamped(av.VideoFrame.from_ndarray(img, format="rgb24").reformat(format="yuv420p"),
                               i, Fraction(1, 30)) for i in range(2)))
    c.close()
    with VideoReader(path) as r:
        assert (r.info.width, r.info.height) == (321, 241)
        f = r[1]
        assert f.shape == (241, 321, 3) and f.flags["C_CONTIGUOUS"]
        assert r.warnings == []
