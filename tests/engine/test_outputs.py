"""Output paths checked against inputs, the cache, each other and what already exists."""

from __future__ import annotations

import os

import pytest

from mcflow.engine.outputs import FRAMES_MANIFEST, OutputError, Place, check_outputs


def never(path) -> bool:
    return False


def check(outs, ins=(), cache=None, wrote=never, tmp=None):
    check_outputs([Place(p, f"out {p.name}") for p in outs], [Place(p, f"in {p.name}") for p in ins],
                  cache=cache or tmp / "cache", wrote=wrote)


@pytest.fixture()
def clip(tmp_path):
    p = tmp_path / "clip.mp4"
    p.write_bytes(b"precious")
    return p


def test_a_new_output_beside_the_input_is_fine(tmp_path, clip):
    check([tmp_path / "out.mp4"], [clip], tmp=tmp_path)
    check([tmp_path / "new" / "deeper" / "out.mp4"], [clip], tmp=tmp_path)


@pytest.mark.parametrize("how", ["same", "symlink", "hardlink", "dotted"])
def test_the_output_may_not_be_the_input(tmp_path, clip, how):
    target = {"same": clip, "dotted": tmp_path / "x" / ".." / "clip.mp4"}.get(how)
    if how == "symlink":
        target = tmp_path / "link.mp4"
        target.symlink_to(clip)
    elif how == "hardlink":
        target = tmp_path / "hard.mp4"
        os.link(clip, target)
    with pytest.raises(OutputError, match="would write over in clip.mp4"):
        check([target], [clip], tmp=tmp_path, wrote=lambda p: True)
    assert clip.read_bytes() == b"precious"


def test_the_output_may_not_hold_or_sit_inside_an_input(tmp_path):
    frames = tmp_path / "frames"
    frames.mkdir()
    (frames / "00000.png").write_bytes(b"png")
    with pytest.raises(OutputError, match="would hold in frames"):
        check([tmp_path], [frames], tmp=tmp_path)
    with pytest.raises(OutputError, match="is inside in frames"):
        check([frames / "out.mp4"], [frames], tmp=tmp_path)
    with pytest.raises(OutputError, match="is inside in frames"):
        check([frames / "sub"], [frames], tmp=tmp_path)


def test_outputs_and_the_cache_stay_apart(tmp_path):
    cache = tmp_path / "cache"
    with pytest.raises(OutputError, match="overlaps the cache"):
        check([cache / "out.mp4"], cache=cache, tmp=tmp_path)
    with pytest.raises(OutputError, match="overlaps the cache"):
        check([tmp_path / "folder"], cache=tmp_path / "folder" / "cache", tmp=tmp_path)


def test_two_outputs_may_not_overlap(tmp_path):
    with pytest.raises(OutputError, match="both write there"):
        check([tmp_path / "a.mp4", tmp_path / "a.mp4"], tmp=tmp_path)
    with pytest.raises(OutputError, match="both write into one folder"):
        check([tmp_path / "frames", tmp_path / "frames" / "x.png"], tmp=tmp_path)


def test_an_existing_file_is_replaced_only_when_mcflow_wrote_it(tmp_path):
    mine = tmp_path / "mine.mp4"
    mine.write_bytes(b"user's")
    with pytest.raises(OutputError, match="exists and mcflow did not write it"):
        check([mine], tmp=tmp_path)
    check([mine], tmp=tmp_path, wrote=lambda p: p == mine)


def test_folders_of_frames(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    check([empty], tmp=tmp_path)
    full = tmp_path / "full"
    full.mkdir()
    (full / "holiday.jpg").write_bytes(b"jpg")
    with pytest.raises(OutputError, match="holds files mcflow did not write"):
        check([full], tmp=tmp_path)
    (full / FRAMES_MANIFEST).write_text("{}")
    check([full], tmp=tmp_path)   # the frame writer checks the manifest in full when it writes


def test_files_and_folders_are_not_confused(tmp_path):
    (tmp_path / "a.mp4").mkdir()
    with pytest.raises(OutputError, match="is a folder; give a file name"):
        check([tmp_path / "a.mp4"], tmp=tmp_path)
    (tmp_path / "frames").write_bytes(b"x")
    with pytest.raises(OutputError, match="is a file; frames are written into a folder"):
        check([tmp_path / "frames"], tmp=tmp_path, wrote=lambda p: True)
    with pytest.raises(OutputError, match="is a file, so"):
        check([tmp_path / "frames" / "out.mp4"], tmp=tmp_path)


def test_a_fifo_is_not_an_output(tmp_path):
    fifo = tmp_path / "pipe.mp4"
    os.mkfifo(fifo)
    with pytest.raises(OutputError, match="not a regular file or folder"):
        check([fifo], tmp=tmp_path)
