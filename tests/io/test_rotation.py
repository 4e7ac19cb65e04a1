"""A display matrix (phones' rotation) is applied on read: frames come out upright, with one warning."""
import itertools

import av
import numpy as np
import pytest

from mcflow.io import VideoReader, open_frames, write_video
from mcflow.io.probe import Orientation
from tests.io import badmedia
from tests.io.conftest import index_frame

W, H = 96, 64


def _direct(img: np.ndarray, o: Orientation) -> np.ndarray:
    """The module docstring's mapping, pixel by pixel: D[y', x'] = S[y, x], x' = a x + c y, y' = b x + d y."""
    h, w = img.shape[:2]
    pts = [(o.a * x + o.c * y, o.b * x + o.d * y, x, y) for y in range(h) for x in range(w)]
    x0, y0 = min(p[0] for p in pts), min(p[1] for p in pts)
    out = np.zeros((h, w, 3) if not o.swaps else (w, h, 3), img.dtype)
    for xd, yd, x, y in pts:
        out[yd - y0, xd - x0] = img[y, x]
    return out


@pytest.mark.parametrize("abcd", [k for k in itertools.product((-1, 0, 1), repeat=4)
                                  if (k[0] == 0) == (k[3] == 0) and (k[1] == 0) == (k[2] == 0)
                                  and (k[0] == 0) != (k[1] == 0)])
def test_orientation_matches_its_definition(abcd):
    img = np.arange(4 * 5 * 3, dtype=np.uint8).reshape(4, 5, 3)
    o = Orientation(*abcd)
    assert np.array_equal(o.apply(img), _direct(img, o)), o.describe()


def test_orientation_names_match_numpy_turns():
    img = np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3)
    assert np.array_equal(Orientation(0, 1, -1, 0).apply(img), np.rot90(img, -1))   # "90° clockwise"
    assert np.array_equal(Orientation(0, -1, 1, 0).apply(img), np.rot90(img, 1))
    assert np.array_equal(Orientation(-1, 0, 0, -1).apply(img), np.rot90(img, 2))
    assert Orientation(0, 1, -1, 0).describe() == "rotated 90° clockwise"


@pytest.mark.parametrize("degrees,name", [(90, "rotated 90° counterclockwise"), (-90, "rotated 90° clockwise"),
                                          (180, "rotated 180°")])
def test_rotated_clip_reads_upright(tmp_path, capsys, degrees, name):
    src = badmedia.h264(tmp_path / "phone.mp4", n=8, w=W, h=H, rotation=degrees)
    with av.open(str(src)) as c:   # the matrix is really in the file, as a player sees it
        assert next(c.decode(video=0)).rotation == (degrees if degrees != 180 else -180)
    with VideoReader(src) as r:
        swapped = degrees % 180 != 0
        assert (r.info.width, r.info.height) == ((H, W) if swapped else (W, H))
        for t in (0, 5):
            # set_display_rotation(d) asks for d degrees counterclockwise: np.rot90(k=d/90) is that turn.
            expect = np.rot90(index_frame(t, W, H), degrees // 90)
            got = r[t]
            assert got.shape == expect.shape and got.flags["C_CONTIGUOUS"]
            assert np.abs(got.astype(int) - expect).mean() < 8, t
            # upside down or sideways, the binary index band would read wrong
            assert np.abs(got[:8].astype(int) - expect[:8]).mean() < 8
    err = capsys.readouterr().err
    assert err.count("mcflow: warning:") == 1
    assert f"phone.mp4: {name} to upright, as its display matrix asks" in err
    with VideoReader(src, quiet=True) as r:
        assert r.warnings == [f"{src}: {name} to upright, as its display matrix asks"]
    assert capsys.readouterr().err == ""


def test_mirrored_matrix_is_applied(tmp_path, capsys):
    src = badmedia.h264(tmp_path / "selfie.mp4", n=3, w=W, h=H, matrix=[-65536, 0, 0, 0, 65536, 0, 0, 0, 1 << 30])
    with VideoReader(src) as r:
        assert np.abs(r[1].astype(int) - index_frame(1, W, H)[:, ::-1]).mean() < 8
    assert "mirrored left-right to upright" in capsys.readouterr().err


def test_upright_output_carries_no_rotation(tmp_path, capsys):
    src = badmedia.h264(tmp_path / "phone.mp4", n=4, w=W, h=H, rotation=-90)
    with open_frames(src) as r:
        write_video(tmp_path / "out.mp4", r, r.info)
    with av.open(str(tmp_path / "out.mp4")) as c:
        f = next(c.decode(video=0))
        assert (f.width, f.height, f.rotation) == (H, W, 0)
    with VideoReader(tmp_path / "out.mp4") as r:
        assert r.warnings == []
