"""The engine keeps the user's work: warnings survive the cache, killed analyses resume, damaged
entries are recomputed however many there are, and outputs never land on inputs."""

from __future__ import annotations

import pytest

from mcflow.engine.run import Runner, RunError
from mcflow.engine.store import Store
from mcflow.engine.worker import forget_values
from mcflow import spec as _spec
from mcflow.nodes import all_ops


def parse_graph(text, **kw):
    """The spec's parse_graph over every registered op."""
    return _spec.parse_graph(text, ops=all_ops(), **kw)


def run(store, text, file="g.yaml"):
    runner = Runner(parse_graph(text, file=file), store)
    return runner, runner.run()


WARN = "mcflow: 1\nnodes:\n  w: {op: t_warn, params: {value: 7}}\n"


def test_warnings_are_said_again_when_the_result_is_cached(ops, store, capsys):
    run(store, WARN)
    assert "mcflow: warning: value 7 looks odd" in capsys.readouterr().err
    ops.LOG.clear()
    run(store, WARN)
    assert ops.LOG == [], "cached"
    assert "value 7 looks odd (node 'w', cached)" in capsys.readouterr().err


def test_resume_computes_only_the_missing_parts(ops, store, monkeypatch):
    text = "mcflow: 1\nnodes:\n  p: {op: t_parts, params: {parts: 5}}\n"
    real = Store.put_record
    calls = {"n": 0}

    def dying_put(self, rec):   # the process dies right after part 2's checkpoint is stored
        real(self, rec)
        if rec.kind == "checkpoint":
            calls["n"] += 1
            if calls["n"] == 3:
                raise KeyboardInterrupt

    monkeypatch.setattr(Store, "put_record", dying_put)
    with pytest.raises(KeyboardInterrupt):
        run(store, text)
    monkeypatch.setattr(Store, "put_record", real)
    assert ops.LOG == [("t_parts", 0), ("t_parts", 1), ("t_parts", 2)]
    ops.LOG.clear()
    runner, _ = run(store, text)
    assert ops.LOG == [("t_parts", 3), ("t_parts", 4)]
    assert runner.value("p") == {"squares": [0, 1, 4, 9, 16]}
    checkpoints = [b for _, b in store.records() if b.get("kind") == "checkpoint"]
    assert checkpoints == [], "checkpoints are dropped once the node's result is stored"


CHAIN = """
mcflow: 1
nodes:
  src:   {op: solid, params: {width: 8, height: 6, frames: 24}}
  copy:  {op: t_paint, inputs: {frames: src}, params: {level: [{frame: 0, value: 1}, {frame: 23, value: 24}]}}
  write: {op: write_video, inputs: {frames: copy}, params: {path: frames}}
"""


def test_many_damaged_entries_are_all_recomputed_in_one_run(ops, store, capsys, workdir):
    runner, _ = run(store, CHAIN)
    frames = runner.value("copy")
    want = [frames.get(t).copy() for t in range(len(frames))]
    (workdir / "frames" / "00003.png").unlink()   # the writer reruns, reading every frame
    for d in frames.digests[::2]:   # 12 damaged frame blobs
        p = store.blob_path(d)
        raw = bytearray(p.read_bytes())
        raw[-5] ^= 0x55
        p.write_bytes(bytes(raw))
    forget_values()
    capsys.readouterr()
    ops.LOG.clear()
    runner, _ = run(store, CHAIN)
    got = runner.value("copy")
    assert [got.get(t).tolist() for t in range(len(got))] == [w.tolist() for w in want]
    err = capsys.readouterr().err
    assert len(ops.LOG) == 12 and err.count("is corrupt") == 12, err


def test_an_entry_damaged_again_after_rewriting_stops_the_run(ops, store, monkeypatch):
    from mcflow.engine.store import CorruptEntry

    run(store, "mcflow: 1\nnodes:\n  n: {op: t_num, params: {value: 3}}\n")
    forget_values()

    def always_bad(self, digest):
        raise CorruptEntry("blob", digest)

    monkeypatch.setattr(Store, "get_blob", always_bad)
    with pytest.raises(RunError, match="again after it was rewritten; the disk"):
        run(store, "mcflow: 1\nnodes:\n  n: {op: t_num, params: {value: 3}}\n")


def test_outputs_are_checked_before_anything_runs(ops, store, tmp_path):
    clip = tmp_path / "clip.mp4"
    clip.write_bytes(b"precious")
    text = f"""
mcflow: 1
nodes:
  n:     {{op: t_num}}
  src:   {{op: read_video, params: {{path: {clip}}}}}
  write: {{op: write_video, inputs: {{frames: src}}, params: {{path: {clip}}}}}
"""
    with pytest.raises(RunError, match="node 'write' .* would write over node 'src'"):
        run(store, text)
    assert ops.LOG == [] and clip.read_bytes() == b"precious"
