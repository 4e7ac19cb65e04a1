"""The code identity of an op is the same whether its modules are parsed or read from the memo a
previous run kept in the store; the memo never stands in for a file whose bytes changed."""

from __future__ import annotations

import pytest

from mcflow.engine import code


@pytest.fixture(autouse=True)
def fresh_memo():
    code.use_memo(None)
    code._parse.cache_clear()
    yield
    code.use_memo(None)


def test_a_memo_gives_the_hash_parsing_gives_without_parsing(monkeypatch):
    parsed = code.module_hash("mcflow.nodes.render")
    entries = code.memo_entries()
    assert entries and code.new_memo_entries() == entries
    code.use_memo(entries)
    code._parse.cache_clear()

    def no_parse(*a):
        raise AssertionError("parsed although the memo holds the file")

    monkeypatch.setattr(code, "_parse", no_parse)
    assert code.module_hash("mcflow.nodes.render") == parsed
    assert code.new_memo_entries() == {}


def test_damaged_or_stale_entries_are_not_used(monkeypatch):
    parsed = code.module_hash("mcflow.nodes.render")
    entries = code.memo_entries()
    bad = {k: ["not-the-hash", []] for k in entries}      # as if the files had other content
    bad_key = {"x" * 64: ["h", ["mcflow.op"]], "y": "garbage", "z": [1, 2, 3]}
    code.use_memo(bad_key)
    code._parse.cache_clear()
    assert code.module_hash("mcflow.nodes.render") == parsed
    # an entry stands in for exactly the bytes it was made from (its key), nothing else
    real = code._stripped(code._module_file("mcflow.nodes.render"))
    code.use_memo(bad)
    assert code._stripped(code._module_file("mcflow.nodes.render")) == ("not-the-hash", ())
    code.use_memo({})
    assert code._stripped(code._module_file("mcflow.nodes.render")) == real


def test_the_memo_is_bounded_and_keeps_what_this_run_used_first():
    code.module_hash("mcflow.nodes.composite")
    used = set(code.memo_entries())
    old = {f"{i:064x}": ["h", []] for i in range(code.MEMO_LIMIT + 10)}
    code.use_memo({**old, **code.memo_entries()})
    code.module_hash("mcflow.nodes.composite")
    kept = code.memo_entries()
    assert len(kept) == code.MEMO_LIMIT and used <= set(kept)


def test_a_run_keeps_the_memo_in_the_store(tmp_path):
    from mcflow.engine.run import Runner
    from mcflow.engine.store import Store
    from mcflow.nodes import all_ops
    from mcflow.spec import parse_graph

    g = parse_graph("mcflow: 1\nnodes:\n  src: {op: synthetic, params: {scene: bounce, frames: 2, width: 64, "
                    "height: 48}}\n", ops=all_ops(), path=tmp_path / "g.yaml")
    store = Store(tmp_path / "cache")
    Runner(g, store).run()
    from mcflow.engine.run import CODE_MEMO

    memo = store.get_json("runs", CODE_MEMO)
    assert memo and all(isinstance(v, list) and len(v) == 2 for v in memo.values())
