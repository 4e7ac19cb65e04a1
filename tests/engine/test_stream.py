"""Streaming a per-frame chain into its sink (mcflow.engine.stream): the same keys, stored frames and
output bytes as running node by node; the sink works while the chain computes; errors stop it cleanly."""

from __future__ import annotations

import json

import pytest

from mcflow import spec as _spec
from mcflow.engine import stream
from mcflow.engine.run import RunError, Runner
from mcflow.engine.store import Store
from mcflow.engine.worker import forget_values
from mcflow.nodes import all_ops

GRAPH = """
mcflow: 1
style: {streak: {width: 2}}
nodes:
  src:   {op: solid, params: {width: 16, height: 12, frames: 30}}
  paint: {op: t_paint, inputs: {frames: src}, params: {level: 1}}
  copy:  {op: t_copy, inputs: {frames: paint}}
  out:   {op: t_sink, inputs: {frames: copy}, params: {path: OUT}}
"""


def runner(tmp_path, store, sets=(), text=GRAPH):
    g = _spec.parse_graph(text.replace("OUT", str(tmp_path / "sums.json")), ops=all_ops(),
                          file=str(tmp_path / "g.yaml"), path=tmp_path / "g.yaml", overrides=list(sets))
    return Runner(g, store)


def results(r, report):
    return {n: (r.planned[n].key, r.data[n]) for n in r.graph.order}, \
        {n: (v.status, v.frames_computed, v.frames_cached) for n, v in report.nodes.items()}


@pytest.fixture
def node_by_node(monkeypatch):
    monkeypatch.setattr(stream, "chain_of", lambda *a: None)


def test_the_chain_and_its_sink_are_found(ops, tmp_path):
    r = runner(tmp_path, Store(tmp_path / "c"))
    r.data["src"] = "x"
    assert stream.chain_of(r, "paint", r.graph.order) == (["paint", "copy"], "out")
    assert stream.chain_of(r, "copy", r.graph.order) == (["copy"], "out")
    assert stream.chain_of(r, "paint", ["src", "paint", "copy"]) is None   # the sink is not to run
    r.executor = type("Pool", (), {"shares_process": False})()   # frames computed in other processes
    assert stream.chain_of(r, "paint", r.graph.order) is None


@pytest.mark.parametrize("sets", [[], ["paint.level=[{frame: 0, value: 1}, {frame: 9, value: 1}, "
                                       "{frame: 10, value: 3, ease: hold}, {frame: 20, value: 1, ease: hold}]"]])
def test_streamed_and_node_by_node_runs_agree(ops, tmp_path, monkeypatch, sets):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir(), b.mkdir()
    ra = runner(a, Store(a / "c"))
    ra.run()                                    # first runs: streamed
    rep_a = runner(a, Store(a / "c"), sets).run() if sets else None
    monkeypatch.setattr(stream, "chain_of", lambda *x: None)
    runner(b, Store(b / "c")).run()
    forget_values()
    rb = runner(b, Store(b / "c"), sets)
    rep_b = rb.run()
    monkeypatch.undo()
    ra = runner(a, Store(a / "c"), sets)
    rep_again = ra.run()
    assert (a / "sums.json").read_text() == (b / "sums.json").read_text()
    keys_b, _ = results(rb, rep_b)
    keys_a, status = results(ra, rep_again)
    keys_a.pop("out"), keys_b.pop("out")   # the sink's key holds its path, which differs
    assert keys_a == keys_b and set(s for s, *_ in status.values()) == {"cached"}
    assert ra.data["out"] == rb.data["out"]
    if sets:   # the keyframe edit recomputes frames 10-19 of paint, and copy follows
        _, status_a = results(ra, rep_a)
        assert status_a["paint"] == ("partial", 10, 20) == results(rb, rep_b)[1]["paint"]
        assert status_a["out"][0] == "computed"


def test_the_sink_reads_frames_while_the_chain_computes(ops, tmp_path):
    runner(tmp_path, Store(tmp_path / "c")).run()
    log = [e for e in ops.LOG if isinstance(e, tuple)]
    first_read = log.index(("t_sink", 0))
    assert first_read < log.index(("t_copy", 29)), log   # frame 0 was written before the last was made
    assert json.loads((tmp_path / "sums.json").read_text())[0] > 0


def test_a_failing_frame_stops_the_sink_and_keeps_the_frames_made(ops, tmp_path):
    text = GRAPH.replace("t_copy, inputs: {frames: paint}", "t_boom, inputs: {frames: paint}, params: {at: 17}")
    store = Store(tmp_path / "c")
    with pytest.raises(RunError, match="node 'copy'.*frame 17 is bad"):
        runner(tmp_path, store, text=text).run()
    assert not (tmp_path / "sums.json").exists()
    ops.LOG.clear()
    fixed = text.replace("at: 17", "at: -1")
    rep = runner(tmp_path, store, text=fixed).run()
    assert rep.nodes["paint"].frames_computed == 30 - 18   # frames 0-17 of paint were kept
    assert json.loads((tmp_path / "sums.json").read_text())


def test_a_failing_sink_fails_the_run_once_naming_it(ops, tmp_path):
    store = Store(tmp_path / "c")
    with pytest.raises(RunError, match="node 'out'.*the disk is full"):
        runner(tmp_path, store, ["out.fail_after=5"]).run()
    rep = runner(tmp_path, store).run()
    assert rep.nodes["out"].status == "computed"


def test_a_sink_that_reads_a_few_frames_does_not_hold_the_chain(ops, tmp_path):
    rep = runner(tmp_path, Store(tmp_path / "c"), ["out.reads=2"]).run()
    assert rep.nodes["copy"].frames_computed == 30
    assert len(json.loads((tmp_path / "sums.json").read_text())) == 2


def test_interrupting_a_stream_leaves_no_partial_output(ops, tmp_path, monkeypatch):
    calls = []
    real = stream.Feed.put

    def put(self, t, array, digest):
        calls.append(t)
        if t == 12:
            raise KeyboardInterrupt
        return real(self, t, array, digest)

    monkeypatch.setattr(stream.Feed, "put", put)
    with pytest.raises(KeyboardInterrupt):
        runner(tmp_path, Store(tmp_path / "c")).run()
    assert not (tmp_path / "sums.json").exists()
    monkeypatch.undo()
    rep = runner(tmp_path, Store(tmp_path / "c")).run()
    assert rep.nodes["copy"].frames_cached == 13   # frames 0-12 were made before the interrupt: all kept


@pytest.mark.slow
@pytest.mark.gl
def test_a_helper_process_renders_ahead_with_the_same_frames(tmp_path, monkeypatch):
    """With a helper (`mcflow run` with -j 2 or more), a GL first node's missing frames are computed in
    another process ahead of the chain: the same frame blobs, the same output bytes."""
    from mcflow.resources import data_dir

    from mcflow.engine import executors

    started = []

    class Counted(executors.ProcessExecutor):
        def __init__(self, jobs):
            started.append(jobs)
            super().__init__(jobs)

    monkeypatch.setattr(executors, "ProcessExecutor", Counted)
    monkeypatch.setattr(stream, "AHEAD_MIN", 4)
    monkeypatch.chdir(tmp_path)
    sets = ["source.frames=10", "source.width=160", "source.height=96"]
    outs = {}
    for helpers in (0, 1):
        d = tmp_path / f"h{helpers}"
        d.mkdir()
        g = _spec.parse_graph((data_dir("graphs") / "demo.yaml").read_text().replace("demo.mp4", str(d / "demo.mp4")),
                              ops=all_ops(), file="demo.yaml", path=tmp_path / "demo.yaml", overrides=sets)
        r = Runner(g, Store(d / "c"), helpers=helpers)
        rep = r.run()
        assert rep.nodes["render"].frames_computed == 10
        outs[helpers] = ((d / "demo.mp4").read_bytes(), r.data["render"], r.data["composite"])
        forget_values()
    assert outs[0] == outs[1] and started == [1]   # the helper ran once, for the run with one
