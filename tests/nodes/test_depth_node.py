"""Depth is its own node: `track` gathers occlusion evidence, `depth` orders the features, and an
edit to the depth code reruns `depth` and what follows, never `track`."""

from __future__ import annotations

from pathlib import Path

import pytest

from mcflow import load_graph
from mcflow.depth.model import DepthOrder
from mcflow.engine import code
from mcflow.engine.run import Runner
from mcflow.engine.store import Store

REPO = Path(__file__).resolve().parents[2]
DEMO = REPO / "graphs" / "demo.yaml"
SETS = ["source.frames=12", "source.width=160", "source.height=96"]


def test_track_code_does_not_reach_the_depth_package():
    assert not [m for m in code.code_modules("mcflow.nodes.track") if m.startswith("mcflow.depth")]
    assert "mcflow.depth.graph" in code.code_modules("mcflow.nodes.depth")
    # render and overlay read the order, not how it is found
    for op in ("mcflow.nodes.render", "mcflow.nodes.overlay"):
        assert "mcflow.depth.graph" not in code.code_modules(op), op


@pytest.mark.slow
def test_an_edit_to_the_depth_graph_code_reruns_depth_not_track(tmp_path, monkeypatch):
    store = Store(tmp_path / "cache")
    g = load_graph(DEMO, SETS)
    first = Runner(g, store).run(["render"])
    assert {"track", "depth", "render"} <= set(first.computed())
    order = Runner(g, store)
    order.run(["depth"])
    assert isinstance(order.value("depth"), DepthOrder) and order.value("depth").codes == {"ball": 0}

    edited = tmp_path / "graph.py"   # mcflow/depth/graph.py with one more statement
    edited.write_text((REPO / "mcflow" / "depth" / "graph.py").read_text() + "\n_EDITED = True\n")
    real = code._module_file
    monkeypatch.setattr(code, "_module_file", lambda name: edited if name == "mcflow.depth.graph" else real(name))
    again = Runner(g, store).run(["render"])
    status = {k: v.status for k, v in again.nodes.items()}
    assert status["track"] == "cached" and status["camera"] == "cached", status
    assert status["depth"] == "computed", status
    # the same codes come out: early cutoff keeps everything after depth cached
    assert status["render"] == "cached", status
