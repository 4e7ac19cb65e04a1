"""Nothing of the user's is lost: outputs never land on inputs, existing files are replaced only
when mcflow wrote them, `clean` removes only what the cache made, and bad paths fail before any
computing."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from mcflow.cli import main
from mcflow.hashing import hash_path

REPO = Path(__file__).resolve().parents[2]


def one_line_error(capsys, *words) -> str:
    """The error said in one line (after any warnings about the graph)."""
    err = "\n".join(x for x in capsys.readouterr().err.strip().splitlines() if not x.startswith("mcflow: warning: "))
    assert err.startswith("mcflow: error: ") and len(err.splitlines()) == 1, err
    for w in words:
        assert w in err, err
    return err


def nothing_computed(workdir) -> bool:
    return not any((workdir / ".mcflow" / "keys").glob("*/*.json"))


@pytest.fixture()
def clip(workdir):
    from mcflow.io import VideoInfo, write_video
    from fractions import Fraction

    frames = [np.full((48, 64, 3), 40 * i, np.uint8) for i in range(4)]
    info = VideoInfo(width=64, height=48, frames=4, fps=Fraction(24), time_base=Fraction(1, 24))
    write_video(workdir / "clip.mp4", frames, info)
    return workdir / "clip.mp4"


@pytest.fixture()
def folder(workdir):
    import cv2

    d = workdir / "frames"
    d.mkdir()
    for i in range(4):
        cv2.imwrite(str(d / f"{i:05d}.png"), np.full((48, 64, 3), 50 * i, np.uint8))
    return d


def graph(workdir, source: str, out: str = "out.mp4", extra: str = "") -> Path:
    g = workdir / "g.yaml"
    g.write_text(f"mcflow: 1\nnodes:\n  source: {{op: read_video, params: {{path: {source}, fps: 24}}}}\n"
                 f"  write:  {{op: write_video, inputs: {{frames: source}}, params: {{path: {out}}}}}\n{extra}")
    return g


def test_the_output_may_not_overwrite_the_source_clip(clip, workdir, capsys):
    before = clip.read_bytes()
    assert main(["run", str(graph(workdir, "clip.mp4")), "-o", "clip.mp4"]) == 2
    one_line_error(capsys, "would write over", "node 'source'", "clip.mp4")
    assert clip.read_bytes() == before and nothing_computed(workdir)


@pytest.mark.parametrize("out", ["frames", "frames/out.mp4", ".", "frames/sub"])
def test_the_output_may_not_be_in_hold_or_be_the_source_folder(folder, workdir, capsys, out):
    before = hash_path(folder)
    assert main(["run", str(graph(workdir, "frames")), "-o", out]) == 2
    err = one_line_error(capsys, "node 'write'")
    assert "would hold" in err or "is inside node 'source'" in err or "would write over node 'source'" in err
    assert hash_path(folder) == before and sorted(p.name for p in folder.iterdir()) == [
        f"{i:05d}.png" for i in range(4)]


def test_the_output_may_not_be_the_graph_file_or_in_the_cache(clip, workdir, capsys):
    g = graph(workdir, "clip.mp4")
    text = g.read_text()
    assert main(["run", str(g), "-o", "g.yaml"]) == 2
    one_line_error(capsys, "the graph file g.yaml")
    assert g.read_text() == text
    assert main(["run", str(g), "-o", ".mcflow/out.mp4"]) == 2
    one_line_error(capsys, "overlaps the cache")


def test_an_existing_file_is_never_replaced_unless_mcflow_wrote_it(clip, workdir, capsys):
    mine = workdir / "out.mp4"
    mine.write_bytes(b"the user's own film")
    g = graph(workdir, "clip.mp4")
    assert main(["run", str(g), "-q"]) == 2
    one_line_error(capsys, "out.mp4 exists and mcflow did not write it")
    assert mine.read_bytes() == b"the user's own film" and nothing_computed(workdir)
    mine.unlink()
    assert main(["run", str(g), "-q"]) == 0
    made = mine.read_bytes()
    mine.unlink()   # gone: rewritten, since mcflow knows it wrote it
    assert main(["run", str(g), "-q"]) == 0 and mine.read_bytes() == made
    mine.write_bytes(made + b"edited")   # the user changed it: no longer what mcflow wrote
    capsys.readouterr()
    assert main(["run", str(g), "-q"]) == 2
    one_line_error(capsys, "or it was changed since")
    assert mine.read_bytes() == made + b"edited"


def test_o_names_its_writer_when_a_graph_has_several(clip, workdir, capsys):
    g = graph(workdir, "clip.mp4", extra="  copy:   {op: write_video, inputs: {frames: source}, "
                                         "params: {path: copy.mp4}}\n")
    assert main(["run", str(g), "-o", "x.mp4"]) == 2
    one_line_error(capsys, "-o needs NODE=PATH", "write, copy")
    assert main(["run", str(g), "-o", "source=x.mp4"]) == 2
    one_line_error(capsys, "node 'source' writes no file")
    assert main(["run", str(g), "-q", "-o", "copy=x.mp4"]) == 0
    assert (workdir / "x.mp4").exists() and (workdir / "out.mp4").exists()
    assert not (workdir / "copy.mp4").exists()


def test_report_and_export_paths_fail_before_computing(clip, workdir, capsys):
    g = graph(workdir, "clip.mp4")
    (workdir / "r").mkdir()
    assert main(["run", str(g), "--report", "r"]) == 2
    one_line_error(capsys, "--report", "is a folder")
    assert main(["export", str(g), "source", "-o", "r"]) == 2
    one_line_error(capsys, "export -o", "is a folder")
    (workdir / "afile").write_text("x")
    assert main(["run", str(g), "--report", "afile/r.json"]) == 2
    one_line_error(capsys, "is a file, so")
    assert main(["run", str(g), "--report", "clip.mp4"]) == 2
    one_line_error(capsys, "would write over")
    assert nothing_computed(workdir)
    assert main(["run", str(g), "-q", "--report", "deep/r.json"]) == 0
    assert main(["run", str(g), "-q", "--report", "deep/r.json"]) == 0, "its own report is replaced"
    assert json.loads((workdir / "deep" / "r.json").read_text())["nodes"]["write"]["status"] == "cached"


def test_an_output_path_that_is_a_folder(clip, workdir, capsys):
    (workdir / "out.mp4").mkdir()
    assert main(["run", str(graph(workdir, "clip.mp4"))]) == 2
    one_line_error(capsys, "out.mp4 is a folder")


@pytest.mark.parametrize("kind", ["fifo", "device"])
def test_fifos_and_devices_are_refused_as_inputs(workdir, capsys, kind):
    if kind == "fifo":
        os.mkfifo(workdir / "pipe.mp4")
        path, word = "pipe.mp4", "FIFO"
    else:
        path, word = "/dev/zero", "a device"
    assert main(["run", str(graph(workdir, path))]) == 2
    one_line_error(capsys, word, "regular files only")


def test_clean_refuses_what_is_not_a_cache(workdir, capsys):
    d = workdir / "documents"
    d.mkdir()
    (d / "thesis.tex").write_text("years of work")
    assert main(["clean", "--cache", str(d)]) == 2
    one_line_error(capsys, "is not an mcflow cache")
    assert (d / "thesis.tex").read_text() == "years of work"
    assert main(["run", str(REPO / "graphs" / "demo.yaml"), "--cache", str(d)]) == 2
    one_line_error(capsys, "is not an mcflow cache")


def test_clean_removes_only_what_the_cache_made(clip, workdir, capsys):
    cache = workdir / "c"
    assert main(["run", str(graph(workdir, "clip.mp4")), "-q", "--cache", str(cache)]) == 0
    mine = [cache / "cas" / "notes.txt", cache / "keys" / "ab" / "mine.json", cache / "tmp" / "draft.txt",
            cache / "runs" / "readme"]
    for p in mine:
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text("mine")
    capsys.readouterr()
    assert main(["clean", "--cache", str(cache)]) == 0
    assert "removed" in capsys.readouterr().out
    assert all(p.read_text() == "mine" for p in mine)
    left = sorted(str(p.relative_to(cache)) for p in cache.rglob("*") if p.is_file()
                  and p.parent.name not in ("locks", "outputs"))
    assert left == sorted(["mcflow-cache.json"] + [str(p.relative_to(cache)) for p in mine])
    assert main(["cache", "--cache", str(cache)]) == 0
    assert " 0 entries, 0 blobs" in capsys.readouterr().out


@pytest.mark.parametrize("args", [["--older-than", "-5"], ["--older-than", "0"], ["--older-than", "nan"],
                                  ["--max-size", "0"], ["--max-size=-1G"], ["--max-size", "lots"]])
def test_clean_refuses_ages_and_sizes_that_make_no_sense(workdir, capsys, args):
    with pytest.raises(SystemExit) as e:
        main(["clean", *args])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "above 0" in err or "not a size" in err, err


@pytest.mark.parametrize("jobs", ["0", "-3", "100000", "two"])
def test_jobs_must_be_a_sane_count(workdir, jobs):
    with pytest.raises(SystemExit) as e:
        main(["run", "demo", "-j", jobs])
    assert e.value.code == 2


def test_synth_never_overwrites_a_file_it_did_not_write(workdir, capsys):
    (workdir / "clip.mp4").write_bytes(b"someone's")
    assert main(["synth", "bounce", "--frames", "3", "--size", "64x48"]) == 2
    one_line_error(capsys, "clip.mp4 exists and mcflow did not write it")
    assert (workdir / "clip.mp4").read_bytes() == b"someone's" and not (workdir / "outlines.json").exists()
    assert main(["synth", "bounce", "--frames", "3", "--size", "64x48", "-o", "b.mp4"]) == 0
    assert main(["synth", "bounce", "--frames", "3", "--size", "64x48", "-o", "b.mp4"]) == 0, "its own: replaced"
    for _ in range(2):   # a folder of frames, made and then replaced
        assert main(["synth", "bounce", "--frames", "3", "--size", "64x48", "-o", "pngs"]) == 0
    assert sorted(p.name for p in (workdir / "pngs").glob("*.png")) == ["00000.png", "00001.png", "00002.png"]


def test_clean_leaves_a_folder_that_only_looks_like_a_cache(workdir, capsys):
    d = workdir / "lookalike"
    for sub in ("cas", "keys", "runs", "files", "tmp"):
        (d / sub).mkdir(parents=True)
        (d / sub / "mine.txt").write_text(sub)
    assert main(["clean", "--cache", str(d)]) == 2
    one_line_error(capsys, "is not an mcflow cache")
    assert sorted(str(p.relative_to(d)) for p in d.rglob("*") if p.is_file()) == [
        f"{sub}/mine.txt" for sub in ("cas", "files", "keys", "runs", "tmp")]


def test_a_cache_made_before_the_marker_is_still_one(clip, workdir, capsys):
    g = graph(workdir, "clip.mp4")
    assert main(["run", str(g), "-q"]) == 0
    (workdir / ".mcflow" / "mcflow-cache.json").unlink()   # as an older mcflow left it: no marker,
    for p in (workdir / ".mcflow" / "outputs").iterdir():   # no record of its outputs but its writers'
        p.unlink()
    (workdir / ".mcflow" / "outputs").rmdir()
    capsys.readouterr()
    assert main(["run", str(g), "-q"]) == 0
    assert "all cached" in capsys.readouterr().err
    assert main(["clean"]) == 0 and (workdir / ".mcflow" / "mcflow-cache.json").is_file()


def test_the_output_may_not_overwrite_a_style_file(clip, workdir, capsys):
    (workdir / "look.yaml").write_text("base: streaks\nstreak: {width: 3}\n")
    g = graph(workdir, "clip.mp4")
    g.write_text(g.read_text().replace("nodes:", "style: look.yaml\nnodes:"))
    assert main(["run", str(g), "-o", "look.yaml"]) == 2
    one_line_error(capsys, "would write over the style file look.yaml")


def test_thumbnails_never_replace_a_users_picture(workdir, capsys):
    (workdir / "thumbs").mkdir()
    (workdir / "thumbs" / "streaks.png").write_bytes(b"my own picture")
    assert main(["styles", "--thumbnails", "thumbs"]) == 2
    assert "the thumbnail streaks.png" in capsys.readouterr().err
    assert (workdir / "thumbs" / "streaks.png").read_bytes() == b"my own picture"


@pytest.mark.slow
def test_a_thumbnail_is_rendered_and_replaced_on_a_rerun(workdir):
    import cv2

    from mcflow.engine.store import Store
    from mcflow.stylesheet import THUMB_SIZE, thumbnails

    store = Store(workdir / "cache")
    [path] = thumbnails(workdir / "thumbs", store=store, names=["streaks"])
    img = cv2.imread(str(path))
    assert img.shape[:2] == THUMB_SIZE[::-1] and img.std() > 5
    assert thumbnails(workdir / "thumbs", store=store, names=["streaks"]) == [path], "its own: replaced"
