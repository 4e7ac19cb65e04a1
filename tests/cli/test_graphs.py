"""Every example graph runs as shipped (on fewer frames), and GL backends agree on the demo."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from mcflow.cli import main
from mcflow.engine.run import Runner
from mcflow.engine.store import Store
from mcflow.resources import data_dir
from mcflow import load_graph

REPO = Path(__file__).resolve().parents[2]
GRAPHS = sorted(data_dir("graphs").glob("*.yaml"))


def test_there_are_example_graphs():
    assert {"demo", "layers", "keyframes"} <= {g.stem for g in GRAPHS}


@pytest.mark.slow
@pytest.mark.parametrize("graph", GRAPHS, ids=[g.stem for g in GRAPHS])
def test_example_graph_runs(graph, workdir):
    """Graphs on a synthetic source run as shipped; graphs on a video file run on `mcflow synth`'s clip,
    which writes the graph's default clip.mp4 and outlines.json."""
    synthetic = load_graph(graph).nodes["source"].op == "synthetic"
    sets = ["source.frames=12"] if synthetic else []
    if not synthetic:
        assert main(["synth", "crossing", "--frames", "12", "--size", "320x180", "--camera", "pan"]) == 0
    assert main(["run", str(graph), *[a for s in sets for a in ("--set", s)], "-q"]) == 0
    g = load_graph(graph, sets)
    from mcflow.op import path_kind

    for name in g.order:
        op = g.op(name)
        for k, p in op.params.items():
            value = g.nodes[name].params.get(k, p.default)
            if path_kind(p.annotation) == "out" and isinstance(value, str):
                out = Path(value)
                assert out.exists(), f"{graph.name}: {name} wrote nothing at {out}"
                if out.is_dir():
                    assert len(list(out.glob("*.png"))) == 12


@pytest.mark.slow
@pytest.mark.gl
def test_egl_and_osmesa_give_the_same_demo_frames(tmp_path):
    """MCFLOW_GL_BACKEND=osmesa renders the demo within 1 level of EGL."""
    sets = ["source.frames=16", "source.width=200", "source.height=120"]
    for backend in ("egl", "osmesa"):
        d = tmp_path / backend
        d.mkdir()
        env = {**os.environ, "MCFLOW_GL_BACKEND": backend, "PYTHONPATH": str(REPO)}
        args = [sys.executable, "-m", "mcflow", "run", str(REPO / "graphs" / "demo.yaml"), "-q"]
        for s in sets:
            args += ["--set", s]
        done = subprocess.run(args, cwd=d, env=env, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
    layers = []
    for backend in ("egl", "osmesa"):
        r = Runner(load_graph(REPO / "graphs" / "demo.yaml", sets), Store(tmp_path / backend / ".mcflow"))
        r.run(["render"])   # all cached; and no writer runs in this process's working directory
        layers.append(r.value("render"))
    a, b = layers
    diff = max(int(np.abs(a.get(t).astype(int) - b.get(t).astype(int)).max()) for t in range(len(a)))
    assert diff <= 1
    assert max(int(a.get(t)[..., 3].max()) for t in range(len(a))) > 100, "the layers hold streaks"


def test_two_runs_of_one_graph_take_turns(tmp_path, capsys):
    g = tmp_path / "g.yaml"
    g.write_text("mcflow: 1\nnodes:\n  source: {op: solid, params: {frames: 3}}\n")
    graph = load_graph(g)
    store = Store(tmp_path / "cache")
    runner = Runner(graph, store)
    from mcflow.hashing import hash_struct

    done = threading.Event()
    with store.lock(hash_struct(["mcflow.Lock/1", str(graph.path)])):
        t = threading.Thread(target=lambda: (Runner(graph, store).run(), done.set()))
        t.start()
        time.sleep(0.3)
        assert not done.is_set(), "the second run must wait for the lock"
    t.join(10)
    assert done.is_set()
    assert "waiting for another mcflow run" in capsys.readouterr().err
    assert runner.run().nodes["source"].status == "cached"
