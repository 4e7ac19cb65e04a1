"""A morph edit recomputes exactly the frames whose resolved style changes: `explain` names them and the
run's report agrees (issue 14: tests pin the frame ranges recomputed by keyframe and morph edits)."""

from __future__ import annotations

import json

import pytest

from mcflow import load_graph
from mcflow.cli import main
from mcflow.resources import data_dir
from mcflow.style import changed_frames, format_ranges, frame_ranges

SHIPPED = "style: {from: streaks, to: echoes, frames: [10, 80], ease: smooth}"


def graph(tmp_path, name: str, style: str):
    text = (data_dir("graphs") / "morph.yaml").read_text()
    assert SHIPPED in text
    text = text.replace(SHIPPED, style).replace("width: 640, height: 360, frames: 90",
                                                "width: 160, height: 96, frames: 24")
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    return path


@pytest.mark.slow
def test_moving_a_morphs_end_recomputes_only_the_frames_it_changes(workdir, capsys):
    old = graph(workdir, "old", "style: {from: streaks, to: echoes, frames: [0, 16], ease: smooth}")
    new = graph(workdir, "new", "style: {from: streaks, to: echoes, frames: [0, 20], ease: smooth}")
    assert main(["run", str(old), "-q"]) == 0
    want = changed_frames(load_graph(old).style, load_graph(new).style, range(24))
    assert frame_ranges(want) == [(1, 19)]   # frame 0 is `streaks` and frames 20+ `echoes` in both
    capsys.readouterr()
    assert main(["explain", str(new)]) == 0
    out = capsys.readouterr().out
    assert f"render: recompute frames {format_ranges(frame_ranges(want))} (19 of 24)" in out
    assert "select: cached" in out and "track: cached" in out
    assert main(["run", str(new), "-q", "--report", "r.json"]) == 0
    nodes = json.loads((workdir / "r.json").read_text())["nodes"]
    assert (nodes["render"]["status"], nodes["render"]["frames_computed"], nodes["render"]["frames_cached"]) \
        == ("partial", 19, 5)
    assert all(nodes[n]["status"] == "cached" for n in ("source", "track", "trails", "sections", "select"))
    # a segment appended after the clip's end changes no frame of it: nothing recomputes
    later = graph(workdir, "later", "style: [{from: streaks, to: echoes, frames: [0, 20], ease: smooth}, "
                                    "{to: blur, frames: [30, 40]}]")
    capsys.readouterr()
    assert main(["explain", str(later)]) == 0
    assert "render: cached" in capsys.readouterr().out
