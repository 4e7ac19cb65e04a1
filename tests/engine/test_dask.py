"""Graphs on a Dask cluster: the same bytes and keys as a serial run, a killed worker retried, a bad
frame failing the run once, the cache on a file:// URL through fsspec."""

from __future__ import annotations

import contextlib
import glob
import json
import os
import textwrap
from pathlib import Path

import pytest

from mcflow.cli import main
from mcflow.engine.plan import RunError
from mcflow.engine.run import Runner
from mcflow.engine.store import Store
from mcflow import spec as _spec
from mcflow.nodes import all_ops

pytestmark = pytest.mark.slow
REPO = Path(__file__).resolve().parents[2]
SMALL = ["source.frames=16", "source.width=160", "source.height=96"]

OPS_MODULE = '''
import os

from mcflow.op import Frame, node


@node("t_dask_mark", per_frame=True)
def t_dask_mark(t, frames: Frame, *, log: str = "", die_at: int = -1, bad_at: int = -1) -> object:
    """Marks the frame; kills its worker the first time it reaches frame die_at; frame bad_at is bad input."""
    if log:
        with open(os.path.join(log, f"{t}.{os.getpid()}"), "w"):
            pass
    if t == die_at and not os.path.exists(os.path.join(log, "died")):
        open(os.path.join(log, "died"), "w").close()
        os._exit(1)   # the worker process dies mid-task, as a machine lost would
    if t == bad_at:
        raise ValueError("this frame's input is bad")
    out = frames.copy()
    out[:4, :4] = t * 10 % 256
    return out


@node("t_dask_whole")
def t_dask_whole(a=None, b=None, *, log: str, value: int = 1) -> dict:
    """A whole-clip node: says where it ran; a negative value is bad input."""
    with open(os.path.join(log, f"whole-{value}.{os.getpid()}"), "w"):
        pass
    if value < 0:
        raise ValueError("a negative value")
    return {"sum": value + (a or {}).get("sum", 0) + (b or {}).get("sum", 0)}
'''

GRAPH = """
mcflow: 1
nodes:
  source: {op: synthetic, params: {scene: bounce, width: 96, height: 64, frames: 24, seed: 2}}
  mark:   {op: t_dask_mark, inputs: {frames: source}, params: {log: LOG, die_at: DIE, bad_at: BAD}}
  write:  {op: write_video, inputs: {frames: mark}, params: {path: OUT}}
"""


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """Two worker processes that can import the test op (its folder on their PYTHONPATH)."""
    distributed = pytest.importorskip("distributed")
    mod_dir = tmp_path_factory.mktemp("daskops")
    (mod_dir / "mcflow_test_dask_ops.py").write_text(textwrap.dedent(OPS_MODULE))
    import sys

    sys.path.insert(0, str(mod_dir))
    import mcflow_test_dask_ops  # noqa: F401 - registers the op here too

    env = {"PYTHONPATH": os.pathsep.join([str(mod_dir), str(REPO)])}
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=50, env=env) as c:
        yield c
    sys.path.remove(str(mod_dir))


def graph(tmp_path, name, die=-1, bad=-1, log=True):
    """The graph writing NAME.mp4; its op logs each frame it runs into a fresh folder (none: log=False)."""
    log = tmp_path / f"log-{name}" if log else None
    if log:
        log.mkdir()
    text = (GRAPH.replace("LOG", json.dumps(str(log or ""))).replace("DIE", str(die)).replace("BAD", str(bad))
            .replace("OUT", json.dumps(str(tmp_path / f"{name}.mp4"))))
    return _spec.parse_graph(text, ops=all_ops(), file=str(tmp_path / f"{name}.yaml")), log


def keys(store: Store) -> dict[str, str]:
    """Every record's key -> its data, but the writer's (its key holds its output path)."""
    out = {}
    for _, body in store.records():
        if not (body.get("extra") or {}).get("outputs"):
            out[body["key"]] = body["data"]
    return out


@contextlib.contextmanager
def on_dask(cluster):
    """A Dask executor on the module's cluster, closed after the block."""
    from mcflow.engine.executors import make_executor

    ex = make_executor("dask", 2, cluster.scheduler_address)
    try:
        yield ex
    finally:
        ex.close()


def failing_run(cluster, graph_, root, match: str) -> None:
    with on_dask(cluster) as ex, pytest.raises(RunError, match=match):
        Runner(graph_, Store(root), ex).run()


def test_a_graph_on_dask_matches_the_serial_run_byte_for_byte(cluster, tmp_path, capsys):
    serial_store = Store(tmp_path / "serial-cache")
    g, _ = graph(tmp_path, "serial", log=False)
    Runner(g, serial_store).run()
    g, _ = graph(tmp_path, "dask", log=False)
    dask_store = Store(f"file://{tmp_path / 'dask-cache'}")   # the cache through fsspec
    with on_dask(cluster) as ex:
        rep = Runner(g, dask_store, ex).run()
    assert rep.nodes["mark"].frames_computed == 24
    assert (tmp_path / "dask.mp4").read_bytes() == (tmp_path / "serial.mp4").read_bytes()
    assert keys(dask_store) == keys(serial_store)
    assert "dask cluster at tcp://" in capsys.readouterr().err


def test_a_worker_killed_mid_run_is_retried_and_the_output_is_the_same(cluster, tmp_path):
    g, _ = graph(tmp_path, "serial")
    Runner(g, Store(tmp_path / "serial-cache")).run()
    g, log = graph(tmp_path, "dask", die=9)
    with on_dask(cluster) as ex:
        Runner(g, Store(tmp_path / "dask-cache"), ex).run()
    assert (log / "died").exists(), "a worker died on frame 9"
    assert len(glob.glob(str(log / "9.*"))) == 2, "frame 9 ran again after its worker died"
    assert (tmp_path / "dask.mp4").read_bytes() == (tmp_path / "serial.mp4").read_bytes()


def test_a_bad_frame_fails_the_run_once_naming_node_and_frame(cluster, tmp_path):
    g, log = graph(tmp_path, "dask", bad=13)
    failing_run(cluster, g, tmp_path / "dask-cache", r"node 'mark' \(t_dask_mark\): frame 13: this frame's input is bad")
    assert len(glob.glob(str(log / "13.*"))) == 1, "a task that raised is not retried"


def test_mcflow_run_executor_dask_starts_a_local_cluster(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    sets = [a for s in SMALL for a in ("--set", s)]
    assert main(["run", "demo", "-q", "-j", "1", "--cache", str(tmp_path / "c1"), "-o", "serial.mp4", *sets]) == 0
    assert main(["run", "demo", "-q", "--executor", "dask", "-j", "2", "--cache", f"file://{tmp_path / 'c2'}",
                 "-o", "dask.mp4", *sets]) == 0
    err = capsys.readouterr().err
    assert "dask local cluster: 2 workers" in err
    assert (tmp_path / "dask.mp4").read_bytes() == (tmp_path / "serial.mp4").read_bytes()
    assert keys(Store(tmp_path / "c1")) == keys(Store(f"file://{tmp_path / 'c2'}"))


WHOLE = """
mcflow: 1
nodes:
  a: {op: t_dask_whole, params: {log: LOG, value: 1}}
  b: {op: t_dask_whole, params: {log: LOG, value: B}}
  c: {op: t_dask_whole, inputs: {a: a, b: b}, params: {log: LOG, value: 100}}
"""


def whole_graph(tmp_path, b: int):
    (tmp_path / "log").mkdir()
    return _spec.parse_graph(WHOLE.replace("LOG", json.dumps(str(tmp_path / "log"))).replace("B", str(b)),
                             ops=all_ops(), file=str(tmp_path / "w.yaml"))


def test_independent_nodes_run_side_by_side_in_workers(cluster, tmp_path):
    g = whole_graph(tmp_path, 20)
    with on_dask(cluster) as ex:
        runner = Runner(g, Store(tmp_path / "cache"), ex)
        rep = runner.run()
        assert runner.value("c") == {"sum": 121}
        assert rep.computed() == ["a", "b", "c"]
        where = {p.name.split(".")[0]: int(p.name.split(".")[1]) for p in (tmp_path / "log").iterdir()}
        assert where["whole-1"] != os.getpid() and where["whole-20"] != os.getpid(), "a and b ran in workers"
        assert where["whole-100"] == os.getpid(), "c, with nothing beside it, ran here"
        serial = Runner(g, Store(tmp_path / "serial-cache"))
        serial.run()
        assert keys(serial.store) == keys(runner.store)


def test_a_failing_node_in_a_worker_names_the_node(cluster, tmp_path):
    failing_run(cluster, whole_graph(tmp_path, -5), tmp_path / "cache", r"node 'b' \(t_dask_whole\): a negative value")
    assert len(glob.glob(str(tmp_path / "log" / "whole--5.*"))) == 1, "not retried"


def test_a_cache_the_workers_cannot_see_is_refused(cluster, tmp_path):
    with on_dask(cluster) as ex:
        here_only = Store(f"memory://mcflow-test-{os.getpid()}")   # lives in this process alone
        here_only.claim()
        with pytest.raises(ValueError, match="not visible from 2 of 2 Dask workers"):
            ex.check_store(str(here_only.root))
        shared = Store(tmp_path / "cache")
        shared.claim()
        ex.check_store(str(shared.root))


def test_the_cli_refuses_a_memory_cache_for_workers(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "demo", "-q", "--executor", "dask", "--cache", "memory://mcflow-cli-test"]) == 2
    assert "lives in this process's memory" in capsys.readouterr().err
    assert main(["run", "demo", "-q", "--scheduler", "tcp://127.0.0.1:1"]) == 2
    assert "--scheduler tcp://127.0.0.1:1 is for --executor dask" in capsys.readouterr().err


TRACK = """
mcflow: 1
nodes:
  source: {op: synthetic, params: {scene: crossing, width: 160, height: 96, frames: 20, seed: 4}}
  camera: {op: camera, inputs: {frames: source}}
  track:  {op: track, inputs: {frames: source, camera: camera}}
  trails: {op: trails, inputs: {track: track}}
  sections: {op: sections, inputs: {trails: trails}}
"""


@pytest.mark.parametrize("kind", ["dask", "process"])
def test_features_and_sections_are_found_in_workers_with_the_serial_result(cluster, tmp_path, kind, monkeypatch):
    from mcflow.cues import sections
    from mcflow.engine.executors import make_executor

    monkeypatch.setattr(sections, "FANOUT_TRAILS", 4)   # this small clip's trails in several tasks

    g = _spec.parse_graph(TRACK, ops=all_ops(), file=str(tmp_path / "t.yaml"))
    serial = Runner(g, Store(tmp_path / "serial-cache"))
    serial.run()
    ex = make_executor(kind, 2, cluster.scheduler_address if kind == "dask" else None)
    ran = []
    real_map = ex.map

    def counted(fn, items):
        items = list(items)
        ran.append((fn.__name__, len(items)))
        return real_map(fn, items)
    ex.map = counted
    try:
        runner = Runner(g, Store(tmp_path / "dask-cache"), ex)
        runner.run()
    finally:
        ex.close()
    assert ("compute_part", 2) in ran, f"both balls tracked as tasks of their own: {ran}"
    assert runner.data["track"] == serial.data["track"], "the same tracks, byte for byte"
    assert len(runner.value("track").features) == 2
    trails = len(runner.value("trails").trails)
    assert trails > 4 and ("compute_part", -(-trails // 4)) in ran, f"sections in tasks of 4 trails: {ran}"
    assert runner.data["sections"] == serial.data["sections"], "the same sections, byte for byte"
