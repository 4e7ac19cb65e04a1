"""The DAG picture (``mcflow graph -o``): laid out by Graphviz's dot where it is installed, by mcflow's
own layered layout where it is not; both deterministic, arrowheads one size."""

from __future__ import annotations

import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest

from mcflow import load_graph
from mcflow.graph_picture import arrow_tip, as_dot, dot_picture, write_picture

DEMO = Path(__file__).resolve().parents[2] / "graphs" / "demo.yaml"
HAS_DOT = shutil.which("dot") is not None


def test_the_dot_source_has_every_node_and_wire():
    g = load_graph(DEMO)
    dot = as_dot(g)
    assert dot.startswith("digraph mcflow {") and "rankdir=LR" in dot
    for name, node in g.nodes.items():
        assert f'"{name}" [label=<<b>{name}</b>' in dot and f">{node.op}</font>" in dot
        for src in node.inputs.values():
            assert f'"{src}" -> "{name}";' in dot
    assert dot.count("->") == sum(len(n.inputs) for n in g.nodes.values())


@pytest.mark.skipif(not HAS_DOT, reason="Graphviz's dot is not installed")
@pytest.mark.parametrize("fmt", ["png", "svg"])
def test_dot_lays_out_the_picture_the_same_every_time(tmp_path, fmt, monkeypatch):
    monkeypatch.delenv("MCFLOW_GRAPHVIZ", raising=False)
    g = load_graph(DEMO)
    a, b = write_picture(g, tmp_path / f"a.{fmt}"), write_picture(g, tmp_path / f"b.{fmt}")
    assert a.read_bytes() == b.read_bytes() == dot_picture(g, fmt)
    if fmt == "png":
        img = cv2.imread(str(a))
        assert img is not None and img.shape[1] > img.shape[0]   # left to right
    else:
        assert "<svg" in a.read_text()[:500] and "composite" in a.read_text()


@pytest.mark.parametrize("fmt", ["png", "svg"])
def test_without_dot_the_own_layout_is_drawn(tmp_path, fmt, monkeypatch):
    monkeypatch.setenv("MCFLOW_GRAPHVIZ", "0")
    g = load_graph(DEMO)
    assert dot_picture(g, fmt) is None
    p = write_picture(g, tmp_path / f"g.{fmt}")
    if fmt == "png":
        assert cv2.imread(str(p)).shape[2] == 3
    else:
        assert p.read_text().startswith("<svg") and p.read_text().count("<rect") == len(g.nodes)
    with pytest.raises(ValueError, match="must be .svg or .png"):
        write_picture(g, tmp_path / "g.jpg")


@pytest.mark.parametrize("length", [20.0, 60.0, 400.0, 1500.0])
def test_arrowheads_are_one_size_at_any_edge_length(length):
    tip = arrow_tip((0, 0), (length, 0))
    assert tip * length == pytest.approx(min(9.0, 0.5 * length))
    assert np.isfinite(arrow_tip((5, 5), (5, 5)))
