"""read_video / write_video as graph nodes: a folder's rate and its sidecar, warnings kept with the result."""

import json

import av
import yaml

from mcflow.cli import main
from mcflow.engine.run import Runner
from mcflow.engine.store import Store
from mcflow import load_graph
from tests.io import badmedia


def _graph(workdir, src, params=None, out="out.mp4"):
    g = workdir / "g.yaml"
    source = {"op": "read_video", "params": {"path": str(src), **(params or {})}}
    write = {"op": "write_video", "inputs": {"frames": "source"}, "params": {"path": str(out)}}
    g.write_text(yaml.safe_dump({"mcflow": 1, "nodes": {"source": source, "write": write}}, sort_keys=False))
    return g


def _run(workdir, graph):
    runner = Runner(load_graph(graph), Store(workdir / ".mcflow"))
    report = runner.run()
    return runner, dict((name, what) for what, name in report.events)


def _rate(path):
    with av.open(str(path)) as c:
        return c.streams.video[0].average_rate


def test_a_folder_is_read_at_its_sidecar_rate_and_keyed_by_it(workdir):
    clip = workdir / "CLIP"
    frames = badmedia.frame_folder(clip / "frames", range(6), fps=None)
    (frames / "meta.json").write_text(json.dumps({"fps": 30}))
    g = _graph(workdir, frames)
    runner, ran = _run(workdir, g)
    clip_value = runner.value("source")
    assert clip_value.info["fps"] == "30/1"
    assert clip_value.rate_from["path"] == str(frames / "meta.json") and len(clip_value.rate_from["content"]) == 32
    assert _rate(workdir / "out.mp4") == 30   # not 24: a 30 fps clip keeps its speed
    _, ran = _run(workdir, g)
    assert ran == {"source": "cached", "write": "cached"}
    (frames / "meta.json").write_text(json.dumps({"fps": 25}))
    runner, ran = _run(workdir, g)
    assert ran == {"source": "computed", "write": "computed"}
    assert _rate(workdir / "out.mp4") == 25


def test_a_sidecar_beside_the_folder_keys_the_node(workdir):
    frames = badmedia.frame_folder(workdir / "CLIP" / "frames", range(3), fps=None)
    (workdir / "CLIP" / "meta.json").write_text(json.dumps({"fps": 30}))
    g = _graph(workdir, frames)
    _run(workdir, g)
    (workdir / "CLIP" / "meta.json").write_text(json.dumps({"fps": 25}))
    _run(workdir, g)
    assert _rate(workdir / "out.mp4") == 25
    (frames / "meta.json").write_text(json.dumps({"fps": 20}))   # a sidecar that was absent, now first
    _run(workdir, g)
    assert _rate(workdir / "out.mp4") == 20


def test_the_fps_param_and_allow_gaps_reach_the_reader(workdir, capsys):
    frames = badmedia.frame_folder(workdir / "frames", [0, 1, 2, 5], fps=None)
    g = _graph(workdir, frames, {"fps": 12, "allow_gaps": True})
    runner, _ = _run(workdir, g)
    assert _rate(workdir / "out.mp4") == 12
    with av.open(str(workdir / "out.mp4")) as c:
        assert sum(1 for _ in c.decode(video=0)) == 4
    assert capsys.readouterr().err.count("frames 3-4 are missing") == 1   # said once, by read_video


def test_write_video_to_a_folder_records_the_rate_and_refuses_foreign_folders(workdir, capfd):
    src = badmedia.h264(workdir / "clip.mp4", n=5, fps=25)
    g = _graph(workdir, src, out="frames_out")
    assert main(["run", str(g), "-q"]) == 0
    with open(workdir / "frames_out" / ".mcflow-frames.json") as f:
        assert json.load(f)["fps"] == "25/1"
    capfd.readouterr()
    theirs = badmedia.frame_folder(workdir / "theirs", range(3))
    before = sorted(p.name for p in theirs.iterdir())
    g = _graph(workdir, src, out="theirs")
    assert main(["run", str(g), "-q"]) == 2
    err = capfd.readouterr().err
    assert len(err.splitlines()) == 1 and err.startswith("mcflow: error: ") and "theirs" in err
    assert sorted(p.name for p in theirs.iterdir()) == before
