"""Engine behaviour with a call log: what recomputes, and what does not."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mcflow.engine.run import Runner
from mcflow.engine.worker import forget_values
from mcflow import spec as _spec
from mcflow.nodes import all_ops

from tests.engine.calllog import assert_ran


def parse_graph(text, **kw):
    """The spec's parse_graph over every registered op."""
    return _spec.parse_graph(text, ops=all_ops(), **kw)

CHAIN = """
mcflow: 1
nodes:
  num:  {op: t_num, params: {value: 11}}
  tens: {op: t_tens, inputs: {num: num}}
  sum:  {op: t_sum, inputs: {a: tens, b: num}, params: {offset: 1}}
"""

FRAMES = """
mcflow: 1
style: {streak: {width: 2}}
nodes:
  src:   {op: solid, params: {width: 8, height: 6, frames: 100}}
  paint: {op: t_paint, inputs: {frames: src}, params: {level: 1}}
  copy:  {op: t_copy, inputs: {frames: paint}}
"""


def run(text, store, sets=(), log=None):
    graph = parse_graph(text, file="g.yaml", overrides=list(sets))
    if log is not None:
        log.clear()
    runner = Runner(graph, store)
    report = runner.run()
    return runner, report


def test_second_run_computes_nothing(ops, store):
    mod = ops
    runner, rep = run(CHAIN, store, log=mod.LOG)
    assert_ran(mod.LOG, did=["t_num", "t_tens", "t_sum"])
    assert runner.value("sum") == {"sum": 1 + 11 + 1}
    _, rep = run(CHAIN, store, log=mod.LOG)
    assert mod.LOG == []
    assert {n: r.status for n, r in rep.nodes.items()} == {"num": "cached", "tens": "cached", "sum": "cached"}


def test_param_change_reruns_only_downstream(ops, store):
    mod = ops
    run(CHAIN, store)
    _, rep = run(CHAIN, store, sets=["sum.offset=5"], log=mod.LOG)
    assert_ran(mod.LOG, did=["t_sum"], did_not=["t_num", "t_tens"])
    assert rep.computed() == ["sum"]


def test_identical_upstream_output_stops_there(ops, store):
    mod = ops
    cut = CHAIN.replace(", b: num", "")
    run(cut, store)
    # 11 -> 12: `num` changes and `tens` recomputes, but yields the same {"tens": 1}
    runner, rep = run(cut.replace("value: 11", "value: 12"), store, log=mod.LOG)
    assert_ran(mod.LOG, did=["t_num", "t_tens"], did_not=["t_sum"])
    assert rep.nodes["sum"].status == "cached"
    assert runner.value("sum") == {"sum": 2}


def test_code_change_reruns_that_op_and_revert_is_a_hit(ops, store):
    original = ops.source("t_sum")
    run(CHAIN, store)
    # a comment or docstring edit is not a code change
    ops.rewrite("t_sum", original.replace("-> dict:\n", '-> dict:\n    "Sum."\n    # why\n'))
    run(CHAIN, store, log=ops.LOG)
    assert ops.LOG == []
    ops.rewrite("t_sum", original.replace('return {"sum": a["tens"]', 'return {"sum": 2 * a["tens"]'))
    runner, rep = run(CHAIN, store, log=ops.LOG)
    assert_ran(ops.LOG, did=["t_sum"], did_not=["t_num", "t_tens"])
    assert runner.value("sum") == {"sum": 2 + 11 + 1}
    ops.rewrite("t_sum", original)
    run(CHAIN, store, log=ops.LOG)
    assert ops.LOG == [], "a revert must be a cache hit"


def test_param_revert_is_a_hit(ops, store):
    mod = ops
    run(CHAIN, store)
    run(CHAIN, store, sets=["num.value=40"])
    run(CHAIN, store, log=mod.LOG)
    assert mod.LOG == []


def _painted(log):
    return sorted(t for e in log if isinstance(e, tuple) and e[0] == "t_paint" for t in [e[1]])


def test_node_param_keyframe_edit_recomputes_only_those_frames(ops, store):
    mod = ops
    run(FRAMES, store)
    edit = "[{frame: 0, value: 1}, {frame: 39, value: 1}, {frame: 40, value: 5, ease: hold}, " \
           "{frame: 80, value: 5}, {frame: 81, value: 1, ease: hold}]"
    runner, rep = run(FRAMES.replace("level: 1", f"level: {edit}"), store, log=mod.LOG)
    assert _painted(mod.LOG) == list(range(40, 81))
    assert rep.nodes["paint"].status == "partial"
    assert (rep.nodes["paint"].frames_computed, rep.nodes["paint"].frames_cached) == (41, 59)
    out = runner.value("copy")
    assert out.get(39)[0, 0, 0] == 10 and out.get(40)[0, 0, 0] == 50 and out.get(81)[0, 0, 0] == 10


def test_style_keyframe_edit_recomputes_only_those_frames(ops, store):
    mod = ops
    run(FRAMES, store)
    edit = "[{frame: 39, value: 2}, {frame: 40, value: 7, ease: hold}, {frame: 80, value: 7}, " \
           "{frame: 81, value: 2, ease: hold}]"
    runner, rep = run(FRAMES.replace("width: 2}", f"width: {edit}}}"), store, log=mod.LOG)
    assert _painted(mod.LOG) == list(range(40, 81))
    copied = sorted(e[1] for e in mod.LOG if isinstance(e, tuple) and e[0] == "t_copy")
    assert copied == list(range(40, 81)), "downstream per-frame op recomputes the same frames only"
    assert runner.value("copy").get(60)[0, 0, 1] == 70


def test_values_survive_a_fresh_process_view(ops, store):
    run(CHAIN, store)
    forget_values()
    runner, _ = run(CHAIN, store)
    assert runner.value("tens") == {"tens": 1}


def test_report_json_shape(ops, store):
    _, rep = run(FRAMES, store)
    js = json.loads(json.dumps(rep.to_json()))
    assert set(js["nodes"]) == {"src", "paint", "copy"}
    assert js["nodes"]["paint"] == {**js["nodes"]["paint"], "status": "computed", "frames_computed": 100,
                                    "frames_cached": 0}
    assert isinstance(js["nodes"]["paint"]["seconds"], float)


@pytest.mark.parametrize("kind", ["thread", "process"])
def test_executors_give_the_same_frames(ops, store, kind, tmp_path):
    from mcflow.engine.executors import make_executor
    from mcflow.engine.store import Store

    serial, _ = run(FRAMES, store)
    graph = parse_graph(FRAMES, file="g.yaml")
    other = Store(tmp_path / f"cache-{kind}")
    ex = make_executor(kind, 2)
    try:
        r = Runner(graph, other, ex)
        r.run()
    finally:
        ex.close()
    assert r.data["copy"] == serial.data["copy"]
    assert np.array_equal(r.value("copy").get(5), serial.value("copy").get(5))
