"""Frame folders: one numbered sequence, gaps refused (or joined on request), the frame rate from a sidecar."""
import json
from fractions import Fraction

import numpy as np
import pytest

from mcflow.io import ImageSequenceReader, PngSequenceWriter, open_frames
from tests.io import badmedia
from tests.io.conftest import decode_index, index_frame

W, H = 64, 48


def test_gaps_are_refused_with_the_missing_numbers(tmp_path):
    f = badmedia.frame_folder(tmp_path / "frames", [0, 1, 2, 3, 4, 8, 9])
    with pytest.raises(ValueError, match=r"frames: frames 5-7 are missing \(numbering runs 0-9\).*allow_gaps: true"):
        ImageSequenceReader(f)


def test_gaps_allowed_are_joined_with_a_warning(tmp_path, capsys):
    f = badmedia.frame_folder(tmp_path / "frames", [0, 1, 2, 3, 4, 8, 9])
    with ImageSequenceReader(f, allow_gaps=True) as r:
        assert [p.name for p in r.files] == ["00000.png", "00001.png", "00002.png", "00003.png", "00004.png",
                                             "00008.png", "00009.png"]
        assert [decode_index(r[t]) for t in range(len(r))] == [0, 1, 2, 3, 4, 8, 9]
    err = capsys.readouterr().err
    assert err.count("mcflow: warning:") == 1 and "frames 5-7 are missing; the 7 frames there are joined up" in err


@pytest.mark.parametrize("numbers,text", [
    ([0, 2], "frame 1 is missing"),
    ([0, 3, 5, 9], "frames 1-2, 4 and 6-8 are missing"),
    ([0, 2, 4, 6, 8, 10, 12], "frames 1, 3, 5, 7 and 2 more gaps are missing"),
])
def test_gap_messages(tmp_path, numbers, text):
    f = badmedia.frame_folder(tmp_path / "frames", numbers, size=(8, 8))
    with pytest.raises(ValueError, match=text):
        ImageSequenceReader(f)


def test_numbering_may_start_anywhere_and_padding_may_vary(tmp_path):
    f = badmedia.frame_folder(tmp_path / "a", range(1, 13), name="shot_{}.jpg", size=(8, 8))
    with ImageSequenceReader(f) as r:
        assert r.files[0].name == "shot_1.jpg" and r.files[-1].name == "shot_12.jpg" and len(r) == 12
    g = badmedia.frame_folder(tmp_path / "b", [98, 99], name="{:02d}.png", size=(8, 8))
    (g / "100.png").write_bytes((g / "99.png").read_bytes())
    with ImageSequenceReader(g) as r:
        assert [p.name for p in r.files] == ["98.png", "99.png", "100.png"]


def test_names_not_numbered_one_way_are_refused(tmp_path):
    f = badmedia.frame_folder(tmp_path / "frames", range(5))
    (f / "00005.jpg").write_bytes((f / "00004.png").read_bytes())
    with pytest.raises(ValueError, match=r"not all numbered the same way \(5 like 00000\.png, but also 00005\.jpg\)"):
        ImageSequenceReader(f)
    g = badmedia.frame_folder(tmp_path / "loose", [], fps=30)
    for name in ("a.png", "b.png"):
        (g / name).write_bytes(badmedia.png_bytes(index_frame(0, 8, 8)))
    with pytest.raises(ValueError, match=r"not numbered \(a\.png, b\.png\)"):
        ImageSequenceReader(g)


def test_one_image_is_a_one_frame_clip_whatever_its_name(tmp_path):
    f = badmedia.frame_folder(tmp_path / "still", [], fps=12)
    (f / "poster.png").write_bytes(badmedia.png_bytes(index_frame(3, W, H)))
    with ImageSequenceReader(f) as r:
        assert len(r) == 1 and decode_index(r[0]) == 3 and r.info.fps == 12


def test_other_files_and_hidden_images_are_ignored(tmp_path):
    f = badmedia.frame_folder(tmp_path / "frames", range(3), size=(8, 8))
    (f / "notes.txt").write_text("x")
    (f / ".00003.png").write_bytes((f / "00002.png").read_bytes())
    (f / "sub").mkdir()
    with ImageSequenceReader(f) as r:
        assert len(r) == 3


# ----------------------------------------------------------------------------- frame rate
def test_fps_param_wins_and_sidecars_give_it_otherwise(tmp_path):
    clip = tmp_path / "CLIP"
    f = badmedia.frame_folder(clip / "frames", range(3), fps=None, size=(8, 8))
    with pytest.raises(ValueError, match=r"has no frame rate; give it: read_video param fps "
                                         r"\(e\.g\. --set NODE\.fps=30\)"):
        ImageSequenceReader(f)
    (clip / "meta.json").write_text(json.dumps({"name": "clip", "fps": 59.898989898989896}))
    with ImageSequenceReader(f) as r:   # beside the frames, as in ../shared/data/CLIP/
        assert r.info.fps == Fraction(5930, 99) and r.fps_from == clip / "meta.json"
        assert r.info.time_base == Fraction(99, 5930)
    (f / "meta.json").write_text(json.dumps({"fps": "30000/1001"}))
    with ImageSequenceReader(f) as r:   # in the folder itself: nearer, so first
        assert r.info.fps == Fraction(30000, 1001) and r.fps_from == f / "meta.json"
    with ImageSequenceReader(f, fps=25) as r:
        assert r.info.fps == 25 and r.fps_from is None


def test_a_meta_json_without_fps_defers_to_the_next(tmp_path):
    clip = tmp_path / "CLIP"
    f = badmedia.frame_folder(clip / "frames", range(2), fps=None, size=(8, 8))
    (f / "meta.json").write_text(json.dumps({"note": "no rate here"}))
    (clip / "meta.json").write_text(json.dumps({"fps": 30}))
    with ImageSequenceReader(f) as r:
        assert r.info.fps == 30 and r.fps_from == clip / "meta.json"


@pytest.mark.parametrize("body,words", [
    ({"fps": None}, r"frame rate is unknown \(.*meta\.json says \"fps\": null\)"),
    ({"fps": -5}, r"meta\.json: \"fps\": fps must be a positive number, got -5"),
    ({"fps": "fast"}, r"got 'fast'"),
    ({"fps": True}, r"got True"),
])
def test_bad_sidecar_fps_is_an_error_naming_the_file(tmp_path, body, words):
    f = badmedia.frame_folder(tmp_path / "frames", range(2), fps=None, size=(8, 8))
    (f / "meta.json").write_text(json.dumps(body))
    with pytest.raises(ValueError, match=words):
        ImageSequenceReader(f)


def test_mcflow_frames_carry_their_rate(tmp_path):
    out = tmp_path / "render"
    with PngSequenceWriter(out, fps=Fraction(24000, 1001)) as w:
        for t in range(3):
            w.write(index_frame(t, W, H))
    (tmp_path / "meta.json").write_text(json.dumps({"fps": 10}))   # the manifest is nearer
    with open_frames(out) as r:
        assert r.info.fps == Fraction(24000, 1001) and r.fps_from == out / ".mcflow-frames.json"
        assert [decode_index(f) for f in r] == [0, 1, 2]


def test_real_clip_folders(capsys):
    from tests.io.conftest import DATA

    with open_frames(DATA / "pingpong_bounce" / "frames") as r:   # CLIP/meta.json says 30
        assert r.info.fps == 30 and len(r) == 157
    with pytest.raises(ValueError, match=r"davis_bus/meta\.json says \"fps\": null"):
        open_frames(DATA / "davis_bus" / "frames")
    with open_frames(DATA / "pendulum_swing" / "frames") as r:
        assert abs(float(r.info.fps) - 59.899) < 1e-3
    assert capsys.readouterr().err == ""


def test_damaged_images_are_errors_naming_the_file(tmp_path, capfd):
    f = badmedia.frame_folder(tmp_path / "frames", range(4))
    (f / "00001.png").write_bytes((f / "00001.png").read_bytes()[:80])
    (f / "00002.png").write_bytes(badmedia.png_declaring(100000, 100000))
    (f / "00003.png").write_bytes(b"")
    with ImageSequenceReader(f) as r:
        assert decode_index(r[0]) == 0
        with pytest.raises(ValueError, match=r"00001\.png: not a readable image \(damaged or cut short\)"):
            r[1]
        with pytest.raises(ValueError, match=r"00002\.png: the PNG declares a size of 100000x100000"):
            r[2]
        with pytest.raises(ValueError, match=r"00003\.png: the image file is empty \(0 bytes\)"):
            r[3]
    assert capfd.readouterr().err == ""   # OpenCV's own complaints are not printed on top
    assert np.array_equal(open_frames(f, fps=30)[0], open_frames(f)[0])
