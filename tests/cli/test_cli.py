"""The command line end to end, on a small version of the demo graph."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from mcflow.cli import main

REPO = Path(__file__).resolve().parents[2]
DEMO = REPO / "graphs" / "demo.yaml"
SMALL = ["--set", "source.frames=24", "--set", "source.width=160", "--set", "source.height=96"]


def report(path: Path) -> dict:
    return json.loads(path.read_text())["nodes"]


def statuses(path: Path) -> dict:
    return {k: v["status"] for k, v in report(path).items()}


@pytest.mark.slow
def test_run_cached_rerun_and_opacity_edit(workdir, capsys):
    assert main(["run", str(DEMO), *SMALL, "--report", "r1.json"]) == 0
    assert (workdir / "demo.mp4").stat().st_size > 1000
    import av

    with av.open("demo.mp4") as c:
        s = c.streams.video[0]
        assert sum(1 for _ in c.decode(s)) == 24
        assert s.average_rate == 30
    assert set(statuses(workdir / "r1.json").values()) == {"computed"}
    assert main(["run", str(DEMO), *SMALL, "--report", "r2.json"]) == 0
    assert set(statuses(workdir / "r2.json").values()) == {"cached"}
    capsys.readouterr()
    assert main(["explain", str(DEMO), *SMALL, "--set", "render.opacity=0.5"]) == 0
    out = capsys.readouterr().out
    assert "render: recompute" in out and "opacity changed: 1.0 -> 0.5" in out
    assert "source: cached" in out and "track: cached" in out
    assert main(["run", str(DEMO), *SMALL, "--set", "render.opacity=0.5", "--report", "r3.json"]) == 0
    st = statuses(workdir / "r3.json")
    assert st["source"] == st["track"] == "cached"
    assert st["render"] == "computed" and st["write"] == "computed"
    assert st["composite"] in ("computed", "partial")
    r3 = report(workdir / "r3.json")
    assert r3["render"]["frames_computed"] == 24


@pytest.mark.slow
def test_style_keyframe_explain_names_the_frame_range(workdir, capsys):
    assert main(["run", str(DEMO), *SMALL, "--report", "r1.json"]) == 0
    from mcflow import load_graph

    w = load_graph(DEMO).style["streak"]["width"]          # the demo's own width, but for frames 10-14
    kf = f"style.streak.width=[{{frame: 0, value: {w}}}, {{frame: 9, value: {w}}}, {{frame: 10, value: 12, ease: hold}}," \
         f" {{frame: 14, value: 12}}, {{frame: 15, value: {w}, ease: hold}}]"
    capsys.readouterr()
    assert main(["explain", str(DEMO), *SMALL, "--set", kf]) == 0
    out = capsys.readouterr().out
    assert "render: recompute frames 10-14 (5 of 24)" in out
    assert main(["run", str(DEMO), *SMALL, "--set", kf, "--report", "r2.json"]) == 0
    r = report(workdir / "r2.json")["render"]
    assert (r["status"], r["frames_computed"], r["frames_cached"]) == ("partial", 5, 19)


def test_output_option_export_graph_and_cache(workdir, capsys):
    assert main(["run", str(DEMO), *SMALL, "-o", "x/out.mp4", "-q"]) == 0
    assert (workdir / "x" / "out.mp4").exists() and not (workdir / "demo.mp4").exists()
    assert main(["export", str(DEMO), "track", *SMALL, "-o", "track.json"]) == 0
    js = json.loads((workdir / "track.json").read_text())
    ball = js["features"]["ball"]["frames"]
    assert len(ball) == 24 and js["frames"] == 24 and "depth" not in js
    assert main(["export", str(DEMO), "depth", *SMALL, "-o", "depth.json"]) == 0
    assert json.loads((workdir / "depth.json").read_text()) == {"depth": {"ball": 0}, "edges": [], "removed": []}
    from mcflow.synth import make_scene

    truth = make_scene("bounce", width=160, height=96, frames=24, seed=1).truth.center["ball"]
    err = np.linalg.norm(np.array([[f["cx"], f["cy"]] for f in ball]) - truth, axis=1)
    assert np.median(err) < 1.0, "the demo tracks the ball"
    assert main(["graph", str(DEMO), "-o", "g.svg"]) == 0
    assert main(["graph", str(DEMO), "-o", "g.png"]) == 0
    out = capsys.readouterr().out
    assert "render (render) <- frames=source, select=select, track=track" in out
    assert "track (track) <- frames=source, camera=camera" in out
    assert "<svg" in (workdir / "g.svg").read_text()[:500] and (workdir / "g.png").stat().st_size > 500
    assert main(["cache"]) == 0
    assert "entries" in capsys.readouterr().out
    assert main(["clean"]) == 0
    assert main(["cache"]) == 0
    assert " 0 entries" in capsys.readouterr().out


def test_version_and_help(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and capsys.readouterr().out.startswith("mcflow 0.")
    for cmd in ("run", "explain", "graph", "export", "clean", "cache", "ops", "demo"):
        with pytest.raises(SystemExit) as e:
            main([cmd, "--help"])
        assert e.value.code == 0
        assert "usage: mcflow" in capsys.readouterr().out


def test_ops_lists_params(capsys):
    assert main(["ops"]) == 0
    out = capsys.readouterr().out
    assert "render (per frame)" in out and "opacity: float in [0, 1] (default 1.0)" in out


def test_missing_input_file_is_a_user_error(workdir, capsys):
    g = workdir / "g.yaml"
    g.write_text("mcflow: 1\nnodes:\n  source: {op: read_video, params: {path: nope.mp4}}\n")
    assert main(["run", str(g)]) == 2
    assert "file not found: nope.mp4" in capsys.readouterr().err


def _decode_all(path: Path) -> list[np.ndarray]:
    import av

    with av.open(str(path)) as c:
        return [f.to_ndarray(format="rgb24") for f in c.decode(video=0)]


@pytest.mark.slow
def test_kill_dash_nine_then_rerun_gives_clean_bytes(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    args = [sys.executable, "-m", "mcflow", "run", str(DEMO), "-q", "--set", "source.frames=60",
            "--set", "source.width=320", "--set", "source.height=180"]
    clean = tmp_path / "clean"
    clean.mkdir()
    subprocess.run(args, cwd=clean, env=env, check=True, capture_output=True)
    killed = tmp_path / "killed"
    killed.mkdir()
    proc = subprocess.Popen(args, cwd=killed, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    keys = killed / ".mcflow" / "keys"
    deadline = time.time() + 60
    while time.time() < deadline and (not keys.exists() or sum(1 for _ in keys.glob("*/*.json")) < 20):
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (killed / "demo.mp4").exists(), "killed before the video was written (test too slow to bite?)"
    done = subprocess.run(args, cwd=killed, env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert (killed / "demo.mp4").read_bytes() == (clean / "demo.mp4").read_bytes()
