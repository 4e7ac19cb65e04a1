"""Writers never destroy what they did not write; a kill leaves the old output or the new one."""
import errno
import json
import os
import signal
import subprocess
import sys
import textwrap
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import xxhash

from mcflow.atomic import host_tag
from mcflow.io import LayerWriter, PngSequenceWriter, VideoWriter, open_frames
from mcflow.io import pngseq
from tests.io import badmedia
from tests.io.conftest import decode_index, index_frame

REPO = Path(__file__).resolve().parents[2]
W, H = 48, 32

HOST = host_tag()


def _write(out, n, start=0, **kw):
    with PngSequenceWriter(out, **kw) as w:
        for t in range(start, start + n):
            w.write(index_frame(t, W, H))
    return out


def _snapshot(folder: Path) -> dict:
    return {p.name: xxhash.xxh3_128_hexdigest(p.read_bytes()) for p in sorted(folder.iterdir()) if p.is_file()}


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_manifest_lists_exactly_what_was_written(tmp_path):
    out = _write(tmp_path / "seq", 4, fps=Fraction(30000, 1001))
    body = json.loads((out / ".mcflow-frames.json").read_text())
    assert (body["format"], body["version"], body["fps"], body["width"], body["height"], body["channels"]) == \
        ("mcflow-frames", 1, "30000/1001", W, H, 3)
    assert [f["name"] for f in body["frames"]] == [f"{i:05d}.png" for i in range(4)]
    for f in body["frames"]:
        data = (out / f["name"]).read_bytes()
        assert f["size"] == len(data) and f["xxh3_128"] == xxhash.xxh3_128_hexdigest(data)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["seq"]


def test_a_folder_of_someone_elses_frames_is_never_touched(tmp_path):
    """Writing 12 frames into a folder of 100 numbered PNGs used to delete 88 of them."""
    theirs = badmedia.frame_folder(tmp_path / "shot", range(100), size=(W, H))
    before = _snapshot(theirs)
    with pytest.raises(ValueError, match=r"shot: holds files mcflow did not write \(00000\.png, 00001\.png, "
                                         r"00002\.png and 98 more\); write into a new or empty folder"):
        _write(theirs, 12)
    assert _snapshot(theirs) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["shot"]   # no temporary folder either


def test_mcflow_may_replace_its_own_frames(tmp_path):
    out = _write(tmp_path / "seq", 10)
    _write(out, 4, start=20)
    assert sorted(p.name for p in out.iterdir()) == [".mcflow-frames.json"] + [f"{i:05d}.png" for i in range(4)]
    with open_frames(out, fps=30) as r:
        assert [decode_index(f) for f in r] == [20, 21, 22, 23]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["seq"]


def test_an_empty_folder_is_filled(tmp_path):
    (tmp_path / "seq").mkdir()
    _write(tmp_path / "seq", 2)
    assert len(list((tmp_path / "seq").glob("*.png"))) == 2


@pytest.mark.parametrize("damage,words", [
    (lambda d: (d / "notes.txt").write_text("mine"), r"it holds files mcflow did not write \(notes\.txt\)"),
    (lambda d: (d / "00001.png").write_bytes(b"edited by hand"),
     r"frames changed since mcflow wrote them \(00001\.png\)"),
    (lambda d: (d / ".mcflow-frames.json").write_text("{"), r"its \.mcflow-frames\.json is damaged"),
    (lambda d: (d / "sub").mkdir(), r"files mcflow did not write \(sub\)"),
])
def test_anything_but_mcflows_own_frames_is_refused(tmp_path, damage, words):
    out = _write(tmp_path / "seq", 4)
    damage(out)
    before = _snapshot(out)
    with pytest.raises(ValueError, match=r"seq: .*" + words):
        _write(out, 2)
    assert _snapshot(out) == before


def test_a_frame_the_user_deleted_is_no_reason_to_refuse(tmp_path):
    out = _write(tmp_path / "seq", 4)
    (out / "00002.png").unlink()
    _write(out, 2)
    assert sorted(p.name for p in out.glob("*.png")) == ["00000.png", "00001.png"]


def test_the_folder_is_checked_again_when_the_frames_are_done(tmp_path):
    out = _write(tmp_path / "seq", 3)
    w = PngSequenceWriter(out)
    w.write(index_frame(0, W, H))
    (out / "arrived.txt").write_text("while rendering")
    with pytest.raises(ValueError, match=r"arrived\.txt"):
        w.close()
    assert "arrived.txt" in _snapshot(out) and len(list(out.glob("*.png"))) == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == ["seq"]


def test_files_arriving_during_the_swap_are_kept(tmp_path, monkeypatch, capsys):
    out = _write(tmp_path / "seq", 3)
    real = pngseq._exchange

    def late(a, b):
        (b / "late.txt").write_text("just in time")   # after the last check, before the swap
        real(a, b)
    monkeypatch.setattr(pngseq, "_exchange", late)
    _write(out, 2, start=7)
    kept = [p for p in tmp_path.iterdir() if p.name.startswith("seq.kept-")]
    assert len(kept) == 1 and _snapshot(kept[0]) == {"late.txt": xxhash.xxh3_128_hexdigest(b"just in time")}
    assert "files that appeared in it while mcflow wrote were kept in" in capsys.readouterr().err
    with open_frames(out, fps=30) as r:
        assert [decode_index(f) for f in r] == [7, 8]


def test_two_renames_where_the_system_cannot_swap(tmp_path, monkeypatch):
    out = _write(tmp_path / "seq", 5)

    def unsupported(a, b):
        raise OSError(errno.EINVAL, "Invalid argument")
    monkeypatch.setattr(pngseq, "_exchange", unsupported)
    _write(out, 2)
    assert sorted(p.name for p in out.iterdir()) == [".mcflow-frames.json", "00000.png", "00001.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["seq"]


def test_layer_folders_follow_the_same_rule(tmp_path):
    theirs = badmedia.frame_folder(tmp_path / "cues", range(5), size=(W, H))
    with pytest.raises(ValueError, match="holds files mcflow did not write"):
        LayerWriter(theirs, W, H, Fraction(24))
    lw = LayerWriter(tmp_path / "mine", W, H, Fraction(24))
    with lw:
        lw.write(np.zeros((H, W, 4), np.uint8))
    with open_frames(tmp_path / "mine") as r:
        assert r.info.fps == 24


def test_a_file_is_not_a_frame_folder(tmp_path):
    (tmp_path / "seq").write_text("a file")
    with pytest.raises(ValueError, match="exists and is not a folder"):
        PngSequenceWriter(tmp_path / "seq")


def test_a_linked_folder_is_written_where_it_points(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    (tmp_path / "link").symlink_to(real)
    _write(tmp_path / "link", 2)
    assert (tmp_path / "link").is_symlink() and len(list(real.glob("*.png"))) == 2


# ------------------------------------------------------------------------- kills and temporaries
_SLOW_WRITER = textwrap.dedent("""
    import sys, time
    from fractions import Fraction
    from tests.io.conftest import index_frame
    from mcflow.io import PngSequenceWriter, VideoWriter
    out, kind = sys.argv[1], sys.argv[2]
    w = PngSequenceWriter(out, fps=30) if kind == "png" else VideoWriter(out, 48, 32, Fraction(30))
    for t in range(40):
        w.write(index_frame(100 + t, 48, 32))
    print("written", flush=True)
    time.sleep(60)
""")


def _kill_mid_write(out: Path, kind: str) -> int:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    p = subprocess.Popen([sys.executable, "-c", _SLOW_WRITER, str(out), kind], cwd=out.parent, env=env,
                         stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "written"
    finally:
        p.send_signal(signal.SIGKILL)
        p.wait()
    return p.pid


def test_kill_nine_leaves_the_old_frames_and_the_next_writer_tidies_up(tmp_path):
    out = _write(tmp_path / "seq", 6)
    before = _snapshot(out)
    pid = _kill_mid_write(out, "png")
    assert _snapshot(out) == before   # the old set, whole
    left = [p.name for p in tmp_path.iterdir() if p.name != "seq"]
    assert left == [next(n for n in left if n.startswith(f".seq.mcflow-tmp-{HOST}-{pid}-"))]
    # Temporaries that are not the dead writer's are left alone: a live run's, another target's.
    live = tmp_path / f".seq.mcflow-tmp-{HOST}-{os.getpid()}-{'a' * 12}"
    live.mkdir()
    other = tmp_path / f".other.mcflow-tmp-{HOST}-{_dead_pid()}-{'b' * 12}"
    other.mkdir()
    _write(out, 2, fps=12)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["seq", live.name, other.name])
    with open_frames(out) as r:
        assert len(r) == 2 and r.info.fps == 12


def test_kill_nine_of_a_video_writer_and_the_next_writer_tidies_up(tmp_path):
    out = tmp_path / "clip.mp4"
    pid = _kill_mid_write(out, "mp4")
    stale = [p for p in tmp_path.iterdir()]
    assert len(stale) == 1 and stale[0].name.startswith(f".clip.mcflow-tmp-{HOST}-{pid}-") and stale[0].suffix == ".mp4"
    foreign = tmp_path / ".clip.tmp-0123456789ab.mp4"   # an older mcflow's: whose it is cannot be told
    foreign.write_bytes(b"x")
    live = tmp_path / f".clip.mcflow-tmp-{HOST}-{os.getpid()}-{'c' * 12}.mp4"
    live.write_bytes(b"y")
    with VideoWriter(out, W, H, Fraction(30)) as w:
        w.write(index_frame(0, W, H))
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["clip.mp4", foreign.name, live.name])


def test_the_engine_knows_the_manifest_by_the_same_name():
    from mcflow.engine.outputs import FRAMES_MANIFEST

    assert pngseq.MANIFEST == FRAMES_MANIFEST
