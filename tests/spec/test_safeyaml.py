"""mcflow.safeyaml: numbers as people write them, no tags, aliases by reference, bounded documents."""

from __future__ import annotations

import math
import os
import time

import pytest
import yaml

from mcflow import safeyaml
from mcflow.safeyaml import MAX_BYTES, MAX_DEPTH, MAX_VALUES, Loader, PureLoader, YamlError, load, read_text

LOADERS = sorted({Loader, PureLoader}, key=lambda c: c.__name__)


@pytest.fixture(params=LOADERS, ids=lambda c: c.__name__)
def loader(request):
    return request.param


def data(text: str, loader=Loader):
    return load(text, loader=loader).data


def error(text: str, loader=Loader) -> YamlError:
    with pytest.raises(YamlError) as info:
        load(text, loader=loader)
    assert "\n" not in str(info.value)
    return info.value


@pytest.mark.parametrize("text, value", [
    ("1e12", 1e12), ("1E3", 1000.0), (".5", 0.5), ("-3", -3), ("+2", 2), ("1_000", 1000),
    ("1.0e+12", 1e12), ("-.5e-3", -0.0005), ("3.", 3.0), ("0x1F", 31), ("0o17", 15), ("0b101", 5),
    ("010", 10), ("1_000.5", 1000.5), ("+.inf", math.inf), ("-.Inf", -math.inf),
])
def test_numbers_as_people_write_them(text, value, loader):
    got = data(f"v: {text}\n", loader)["v"]
    assert got == value and type(got) is type(value)


@pytest.mark.parametrize("text", ["2024-01-01", "1:30", "1e", "1__0", "_1", ".", "e3", "nan", "inf",
                                  "0x", "1.2.3", "'1e3'", '"12"', "1 000"])
def test_what_is_not_a_number_stays_text(text, loader):
    assert isinstance(data(f"v: {text}\n", loader)["v"], str)


def test_plain_values(loader):
    d = data("a: yes\nb: off\nc: ~\nd:\ne: !!str 5\nf: !!float 3\ng: !!int '7'\ni: .NaN\n", loader)
    assert d["a"] is True and d["b"] is False and d["c"] is None and d["d"] is None
    assert d["e"] == "5" and d["f"] == 3.0 and type(d["f"]) is float and d["g"] == 7
    assert math.isnan(d["i"])


def test_pyyaml_itself_is_left_alone():
    assert yaml.safe_load("v: 1e3") == {"v": "1e3"}   # YAML 1.1 as PyYAML reads it: no global change
    assert yaml.safe_load("v: 010") == {"v": 8}


def test_one_loader_per_document():
    made = []

    class Counting(Loader):
        def __init__(self, stream):
            made.append(1)
            super().__init__(stream)

    text = "nodes:\n" + "".join(f"  n{i}: {{op: solid, params: {{width: {i}, frames: 1e3}}}}\n" for i in range(200))
    assert len(load(text, loader=Counting).data["nodes"]) == 200
    assert made == [1]


@pytest.mark.parametrize("text, needle", [
    ("a: !!python/name:os.system x\n", "unsupported YAML tag '!!python/name:os.system'"),
    ("a: !!python/object/apply:os.system [ls]\n", "unsupported YAML tag '!!python/object/apply:os.system'"),
    ("a: !custom 3\n", "unsupported YAML tag '!custom'"),
    ("a: !!binary aGk=\n", "unsupported YAML tag '!!binary'"),
    ("a: !!timestamp 2024-01-01\n", "unsupported YAML tag '!!timestamp'"),
    ("a: !!set {x}\n", "unsupported YAML tag '!!set'"),
    ("a: !!omap [b: 1]\n", "unsupported YAML tag '!!omap'"),
    ("a: !!map [1]\n", "unsupported YAML tag '!!map'"),
    ("a: !!int x\n", "'x' is not a valid !!int"),
])
def test_tags_are_refused_with_their_line(text, needle, loader):
    e = error("ok: 1\n" + text, loader)
    assert needle in str(e) and e.line == 2 and not e.syntax


def test_aliases_are_the_same_object_and_merge_keys_work(loader):
    d = data("base: &b {width: 3, frames: 1e3}\nx: *b\ny: {<<: *b, width: 4}\nz: {<<: [{a: 1}, {a: 2, b: 2}]}\n",
             loader)
    assert d["x"] is d["base"]
    assert d["y"] == {"width": 4, "frames": 1000.0} and d["base"]["width"] == 3
    assert d["z"] == {"a": 1, "b": 2}   # the first mapping of a merge list wins


def test_alias_lines_point_at_the_alias():
    doc = load("base: &b\n  width: 3\nx: *b\n")
    assert safeyaml.line_of(doc.lines, ("x", "width")) == 3
    assert safeyaml.line_of(doc.lines, ("base", "width")) == 2


def bomb(levels: int = 9) -> str:
    text = 'a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
    for i in range(1, levels):
        prev, cur = chr(96 + i), chr(97 + i)
        text += f"{cur}: &{cur} [{', '.join(['*' + prev] * 9)}]\n"
    return text


def test_alias_bomb_is_refused_at_once(loader):
    text = bomb()
    assert len(text) < 800
    start = time.perf_counter()
    e = error(text, loader)
    assert time.perf_counter() - start < 1.0
    assert f"expands to more than {MAX_VALUES} values" in str(e) and "alias '*" in str(e)
    assert e.line is not None


def test_a_bomb_of_merge_keys_is_refused(loader):
    text = "a: &a {x: 1, y: 2, z: 3, w: 4}\n"
    for i in range(1, 12):
        text += f"l{i}: &l{i} [{', '.join(['*' + ('a' if i == 1 else f'l{i - 1}')] * 8)}]\n"
    assert "expands to more than" in str(error(text, loader))


@pytest.mark.parametrize("text, needle", [
    ("a: &a [1, *a]\n", "alias '*a' refers to a list or mapping that holds it"),
    ("a: &a {b: *a}\n", "alias '*a' refers to a list or mapping that holds it"),
    ("a: *nope\n", "alias '*nope' has no anchor '&nope' before it"),
    ("a: {<<: 3}\n", "a merge key '<<' needs a mapping"),
    ("? [a, b]\n: 1\n", "a mapping key must be a plain value"),
    ("k: &k [1]\n? *k\n: 2\n", "a mapping key must be a plain value"),
    ("a: 1\nb: 2\na: 3\n", "'a' is given twice (also on line 1); keep one"),
    ("a: 1\n---\nb: 2\n", "more than one YAML document"),
    ("a: [1, 2\n", "not valid YAML"),
    ("a: b: c\n", "not valid YAML"),
    ("a: \x07\n", "control character U+0007"),
    ("a: " + "9" * 200 + "\n", "has 200 characters; write at most 100"),
])
def test_malformed_documents(text, needle, loader):
    assert needle in str(error(text, loader))


def test_duplicates_are_found_at_every_level(loader):
    e = error("nodes:\n  a:\n    params: {w: 1, w: 2}\n", loader)
    assert "'w' is given twice" in str(e) and e.line == 3 and e.path == ("nodes", "a", "params", "w")


@pytest.mark.parametrize("depth", [MAX_DEPTH + 1, 5000, 100_000])
def test_deep_flow_nesting_is_refused_without_recursion(depth, loader):
    e = error("a: " + "[" * depth + "]" * depth + "\n", loader)
    assert f"nest more than {MAX_DEPTH} levels" in str(e)


def test_deep_block_nesting_is_refused_at_its_line(loader):
    text = "".join("  " * i + f"k{i}:\n" for i in range(300))
    e = error(text, loader)
    assert f"nest more than {MAX_DEPTH} levels" in str(e) and e.line == MAX_DEPTH + 1


def test_nesting_at_the_limit_is_fine(loader):
    d = data("[" * MAX_DEPTH + "]" * MAX_DEPTH, loader)
    for _ in range(MAX_DEPTH - 1):
        d = d[0]
    assert d == []


def test_aliases_cannot_nest_past_the_limit(loader):
    text = "a0: &a0 [1]\n" + "".join(f"a{i}: &a{i} [*a{i - 1}]\n" for i in range(1, 2 * MAX_DEPTH))
    assert f"nests lists and mappings more than {MAX_DEPTH} levels" in str(error(text, loader))


def test_many_values_are_refused(loader, monkeypatch):
    monkeypatch.setattr(safeyaml, "MAX_VALUES", 1000)   # the same code path as 200000, 200 times faster
    assert len(data("a: [" + ",".join(["1"] * 997) + "]\n", loader)["a"]) == 997  # + the mapping, its key and the list
    e = error("a: [" + ",".join(["1"] * 998) + "]\n", loader)
    assert "holds more than 1000 values" in str(e)


def test_the_real_value_bound_is_quick():
    start = time.perf_counter()
    assert f"holds more than {MAX_VALUES} values" in str(error("a: [" + ",".join(["1"] * (MAX_VALUES + 1)) + "]"))
    assert time.perf_counter() - start < 5


def test_empty_documents():
    assert data("") is None and data("# nothing\n") is None and data("---\n") is None


# --------------------------------------------------------------------------- files
def test_read_text_refusals(tmp_path):
    def refused(name: str, content: bytes | None, needle: str, line=None):
        p = tmp_path / name
        if content is not None:
            p.write_bytes(content)
        with pytest.raises(YamlError) as info:
            read_text(p, "graph file")
        assert needle in str(info.value), str(info.value)
        assert info.value.line == line

    refused("missing.yaml", None, "graph file not found")
    (tmp_path / "folder.yaml").mkdir()
    refused("folder.yaml", None, "the graph file is a folder")
    refused("utf16.yaml", "mcflow: 1\n".encode("utf-16"), "UTF-16 or UTF-32")
    refused("utf16be.yaml", "mcflow: 1\n".encode("utf-16-be"), "looks like UTF-16")
    refused("utf32.yaml", "mcflow: 1\n".encode("utf-32"), "UTF-16 or UTF-32")
    refused("nul.yaml", b"mcflow: 1\nnodes: \x00\n", "holds a NUL byte", 2)
    refused("latin1.yaml", "mcflow: 1\n# caf\xe9\n".encode("latin-1"), "not UTF-8 text (byte 0xe9)", 2)
    refused("big.yaml", b"# " + b"x" * MAX_BYTES + b"\n", "mcflow reads at most 1.0 MB")


def test_read_text_accepts_a_bom(tmp_path):
    p = tmp_path / "bom.yaml"
    p.write_bytes(b"\xef\xbb\xbfmcflow: 1\n")
    assert data(read_text(p)) == {"mcflow": 1}


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "graph.yaml"
    os.mkfifo(fifo)
    start = time.perf_counter()
    with pytest.raises(YamlError, match="not a regular file"):
        read_text(fifo)
    assert time.perf_counter() - start < 1.0


def test_lone_surrogates_from_the_command_line(loader):
    msg = str(error("a: \udcff\n", loader))
    assert "not valid Unicode" in msg or "control character U+DCFF" in msg
