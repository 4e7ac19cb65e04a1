"""``FrameSize`` inputs: a per-frame op that needs only the size of frame t (``render``) is given
(height, width) without the frame being decoded, in the stream and in worker processes alike."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mcflow import spec as _spec
from mcflow.engine.executors import make_executor
from mcflow.engine.run import Runner
from mcflow.engine.store import Store
from mcflow.engine.worker import forget_values
from mcflow.io import VideoWriter
from mcflow.nodes import all_ops
from mcflow.nodes.read_video import VideoClip

GRAPH = """
mcflow: 1
nodes:
  src:  {op: read_video, params: {path: CLIP}}
  size: {op: t_size, inputs: {frames: src}}
  out:  {op: t_sink, inputs: {frames: size}, params: {path: OUT}}
"""


def clip(path, w=34, h=26, n=5):
    with VideoWriter(path, w, h, 25) as wr:
        for t in range(n):
            wr.write(np.full((h, w, 3), 20 * t, np.uint8))
    return path


@pytest.mark.parametrize("w, h", [(34, 26), (33, 25), (64, 48)])
def test_a_clip_says_each_frame_size_as_decoding_gives_it(tmp_path, w, h):
    c = all_ops()["read_video"].fn(path=str(clip(tmp_path / "c.mp4", w, h)), code="x")
    assert isinstance(c, VideoClip)
    assert [c.size(t) for t in range(len(c))] == [c.get(t).shape[:2] for t in range(len(c))] == [(h, w)] * 5


@pytest.mark.parametrize("executor", ["serial", "process"])
def test_a_size_input_gets_the_size_and_no_frame_is_decoded(ops, tmp_path, monkeypatch, executor):
    text = GRAPH.replace("CLIP", str(clip(tmp_path / "c.mp4"))).replace("OUT", str(tmp_path / "sums.json"))
    g = _spec.parse_graph(text, ops=all_ops(), file=str(tmp_path / "g.yaml"), path=tmp_path / "g.yaml")

    def no_decode(self, t):
        raise AssertionError(f"frame {t} of the source was decoded")

    if executor == "serial":   # a worker process would not see the patch: there the output is checked
        monkeypatch.setattr(VideoClip, "get", no_decode)
    rep = Runner(g, Store(tmp_path / "c"), executor=make_executor(executor, 2)).run()
    assert rep.nodes["size"].frames_computed == 5
    # the sink's sums: frame t is 26 x 34 x 3 values of t
    assert json.loads((tmp_path / "sums.json").read_text()) == [26 * 34 * 3 * t for t in range(5)]
    if executor == "serial":
        assert [e for e in ops.LOG if e[0] == "t_size"] == [("t_size", t, (26, 34)) for t in range(5)]
    forget_values()
