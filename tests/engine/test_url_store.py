"""A store on an fsspec URL (``memory://``, ``file://``): the guarantees of the folder store."""

from __future__ import annotations

import threading
import uuid

import pytest

from mcflow.engine.files import FsspecFiles
from mcflow.engine.run import Runner
from mcflow.engine.store import CorruptEntry, Record, Store
from mcflow.engine.worker import forget_values
from mcflow import spec as _spec
from mcflow.nodes import all_ops

from tests.engine.test_store import CHAIN


@pytest.fixture(params=["memory", "file"])
def url_store(request, tmp_path):
    if request.param == "memory":
        url = f"memory://mcflow-test-{uuid.uuid4().hex}"
    else:
        url = f"file://{tmp_path / 'cache'}"
    store = Store(url)
    yield store
    if request.param == "memory" and store.files.fs.exists(store.files.base):
        store.files.fs.rm(store.files.base, recursive=True)


def run(store, text=CHAIN):
    runner = Runner(_spec.parse_graph(text, ops=all_ops(), file="g.yaml"), store)
    return runner, runner.run()


def test_url_store_is_backed_by_fsspec(url_store):
    assert isinstance(url_store.files, FsspecFiles)
    assert str(url_store.root).startswith(("memory://", "file://"))


def test_blob_round_trip_and_corruption(url_store):
    d = url_store.put_blob(b"hello")
    assert url_store.get_blob(d) == b"hello"
    assert url_store.put_blob(b"hello") == d
    url_store.files.fs.pipe_file(f"{url_store.files.base}/cas/{d[:2]}/{d}", b"hellp")
    with pytest.raises(CorruptEntry):
        url_store.get_blob(d)
    assert not url_store.has_blob(d), "a corrupt blob is removed"


def test_records_and_a_cached_rerun(ops, url_store):
    _, rep = run(url_store)
    assert rep.computed() == ["num", "tens", "sum"]
    forget_values()
    runner, rep = run(url_store)
    assert rep.computed() == []
    assert runner.value("sum") == {"sum": 1}
    st = url_store.stats()
    assert st["records"] == 3 and st["blobs"] >= 3
    url_store.clean()
    assert url_store.stats()["records"] == 0 and url_store.stats()["blobs"] == 0


def test_a_damaged_record_is_a_miss(url_store, capsys):
    d = url_store.put_blob(b"x")
    url_store.put_record(Record("a" * 32, d))
    assert url_store.get_record("a" * 32).data == d
    rel = f"keys/aa/{'a' * 32}.json"
    url_store.files.fs.pipe_file(f"{url_store.files.base}/{rel}", b'{"v": 1, "key": "broken"')
    assert url_store.get_record("a" * 32) is None
    assert "corrupt" in capsys.readouterr().err
    assert not url_store.files.isfile(rel), "a corrupt record is removed"


def test_nothing_half_written_is_visible(url_store, monkeypatch):
    """On a disk a write that fails before its rename leaves no entry and no temporary; on an object
    store an entry is one whole put of its bytes (nothing streamed, nothing under another name)."""
    from mcflow.hashing import hash_bytes

    fs = url_store.files.fs
    url_store.put_blob(b"warm-up")   # the root and tmp/ exist
    data = b"precious" * 100
    if url_store.files.atomic_put:
        puts = []
        real = fs.pipe_file
        monkeypatch.setattr(fs, "pipe_file", lambda path, value, **kw: puts.append((path, value)) or real(path, value, **kw))
        d = url_store.put_blob(data)
        assert puts == [(f"{url_store.files.base}/cas/{d[:2]}/{d}", data)]
    else:
        def broken(a, b, **kw):
            raise OSError("disk full")
        monkeypatch.setattr(fs, "mv", broken)
        with pytest.raises(OSError):
            url_store.put_blob(data)
        monkeypatch.undo()
        assert not url_store.has_blob(hash_bytes(data))
    assert url_store.files.names("tmp") == []


def test_concurrent_writers_of_one_key(url_store):
    data = bytes(range(256)) * 400
    errors = []

    def write():
        try:
            for _ in range(20):
                d = url_store.put_blob(data)
                url_store.put_record(Record("b" * 32, d, "value"))
        except BaseException as e:   # pragma: no cover - reported below
            errors.append(e)
    threads = [threading.Thread(target=write) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    rec = url_store.get_record("b" * 32)
    assert url_store.get_blob(rec.data) == data
    assert url_store.files.names("tmp") == []


def test_a_protocol_that_cannot_write_whole_is_refused():
    with pytest.raises(ValueError, match="whole"):
        Store("simplecache::memory://mcflow-test-refused")


@pytest.mark.parametrize("url", ["reference://", "nosuchprotocol://x/y", "arrow_hdfs://x"])
def test_a_url_fsspec_cannot_open_is_a_clear_error(url):
    with pytest.raises(ValueError, match="^cache "):
        Store(url)
