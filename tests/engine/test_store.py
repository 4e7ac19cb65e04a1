"""The store: atomic entries, checksums, corruption recovery, cleaning."""

from __future__ import annotations

import os
import time

import pytest

from mcflow.engine.run import Runner
from mcflow.engine.store import CorruptEntry, Record, Store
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
  sum:  {op: t_sum, inputs: {a: tens}}
"""


def run(store, text=CHAIN):
    runner = Runner(parse_graph(text, file="g.yaml"), store)
    return runner, runner.run()


def test_blob_round_trip_and_checksum(store):
    d = store.put_blob(b"hello")
    assert store.get_blob(d) == b"hello"
    path = store.blob_path(d)
    path.write_bytes(b"hellp")
    with pytest.raises(CorruptEntry):
        store.get_blob(d)
    assert not path.exists(), "a corrupt blob is removed"


def test_no_temporary_files_left(store):
    for i in range(5):
        store.put_blob(bytes([i]) * 100)
    assert list((store.root / "tmp").iterdir()) == []


@pytest.mark.parametrize("damage", ["flip", "truncate"])
def test_corrupt_value_is_recomputed_with_a_warning(ops, store, capsys, damage):
    runner, _ = run(store)
    path = store.blob_path(runner.data["tens"])
    data = bytearray(path.read_bytes())
    if damage == "flip":
        data[len(data) // 2] ^= 0xFF
    else:
        data = data[: len(data) // 2]
    path.write_bytes(bytes(data))
    forget_values()
    ops.LOG.clear()
    runner2, rep = run(store)
    assert_ran(ops.LOG, did=["t_tens"], did_not=["t_num"])
    assert "corrupt" in capsys.readouterr().err
    assert runner2.value("sum") == runner.value("sum")


def test_corrupt_record_is_ignored_with_a_warning(ops, store, capsys):
    runner, rep = run(store)
    rec_path = store.root / "keys" / rep.nodes["sum"].key[:2] / f"{rep.nodes['sum'].key}.json"
    rec_path.write_text(rec_path.read_text().replace('"data"', '"dada"'))
    ops.LOG.clear()
    run(store)
    assert_ran(ops.LOG, did=["t_sum"], did_not=["t_num", "t_tens"])
    assert "corrupt" in capsys.readouterr().err


def test_corrupt_frame_blob_is_recomputed(ops, store, capsys):
    text = """
mcflow: 1
nodes:
  src:  {op: solid, params: {width: 8, height: 6, frames: 12}}
  copy: {op: t_paint, inputs: {frames: src}, params: {level: [{frame: 0, value: 1}, {frame: 11, value: 12}]}}
"""
    runner, _ = run(store, text)
    frames = runner.value("copy")
    p = store.blob_path(frames.digests[3])
    raw = bytearray(p.read_bytes())
    raw[-5] ^= 0x55
    p.write_bytes(bytes(raw))
    with pytest.raises(CorruptEntry):
        frames.get(3)
    ops.LOG.clear()
    runner, _ = run(store, text)
    assert [e for e in ops.LOG if isinstance(e, tuple)] == [("t_paint", 3)]
    assert runner.value("copy").get(3).shape == (6, 8, 3)


def test_clean_everything_by_age_and_by_size(ops, store):
    run(store)
    st = store.stats()
    assert st["records"] == 3 and st["blobs"] >= 3
    # make one record old: only it (and its unreferenced blob) goes
    old = next(p for p, b in store.records())
    past = time.time() - 10 * 86400
    os.utime(store.root / old, (past, past))
    store.clean(older_than_days=5)
    assert store.stats()["records"] == 2
    store.clean(max_bytes=0)
    assert store.stats()["records"] == 0 and store.stats()["blobs"] == 0
    run(store)
    store.clean()
    assert store.stats() == {**store.stats(), "records": 0, "blobs": 0, "bytes": 0}


def test_record_with_missing_blob_is_a_miss(store):
    store.put_record(Record("k" * 32, "0" * 32))
    assert store.get_record("k" * 32) is None


def test_file_hash_memo_rechecks_on_change(store, tmp_path):
    f = tmp_path / "x.bin"
    f.write_bytes(b"abc")
    h1 = store.file_hash(f)
    f.write_bytes(b"abcd")
    assert store.file_hash(f) != h1
    assert store.file_hash(f) == store.file_hash(f)


def test_default_root_follows_env(monkeypatch, tmp_path):
    monkeypatch.setenv("MCFLOW_CACHE", str(tmp_path / "elsewhere"))
    assert Store().root == tmp_path / "elsewhere"
    monkeypatch.delenv("MCFLOW_CACHE")
    monkeypatch.chdir(tmp_path)
    assert Store().root == tmp_path / ".mcflow"
