"""Fuzzing the spec loader: a valid graph with one field broken is accepted or refused in one line.

Starting from the shipped graphs, one thing is broken (a value replaced by a wrong type, an
out-of-range or non-finite number, garbage text or a deep structure; a key removed, renamed or
added; or the YAML text itself cut, spliced or sprinkled with YAML punctuation), and the loader
must either accept it or raise a one-line :class:`SpecError`: never another exception, never a
hang. Bounded for CI: a few hundred examples, each timed.
"""

from __future__ import annotations

import contextlib
import copy
import io
import tempfile
import time
from pathlib import Path

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mcflow.cli import main
from mcflow.resources import data_dir
from mcflow.safeyaml import load
from mcflow.spec import Graph, SpecError
from mcflow import spec as _spec
from mcflow.nodes import all_ops


def parse_graph(text, **kw):
    """The spec's parse_graph over every registered op."""
    return _spec.parse_graph(text, ops=all_ops(), **kw)

TEXTS = {p.stem: p.read_text(encoding="utf-8") for p in sorted(data_dir("graphs").glob("*.yaml"))}
GRAPHS = {name: load(text).data for name, text in TEXTS.items()}
PER_EXAMPLE_S = 5.0   # a hang shows as a timing failure, never as a stuck CI job

fuzz = settings(max_examples=200, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def nested(depth: int, leaf):
    for _ in range(depth):
        leaf = [leaf]
    return leaf


numbers = st.one_of(
    st.integers(-10**30, 10**30), st.sampled_from([0, -1, 1, 2**31, 2**63, 10**12, 100_001, 16_385]),
    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, -0.0, 1e-300, 1e300, 0.5, -1.5]))
garbage = st.one_of(
    st.none(), st.booleans(), numbers, st.text(max_size=40),
    st.sampled_from(["", "!!python/name:os.system", "*x", "&a", "[", "{", "'", "1e999", ".nan", "-.inf",
                     "1_000", "0x1F", "<<", "~", "null", "no_such_node", "clip.mp4", "\x00", "a\nb", "../" * 40,
                     "ghosts", "default", "streaks.yaml", "linear", "hold"]),
    st.lists(numbers, max_size=5), st.dictionaries(st.text(max_size=8), numbers, max_size=3),
    st.lists(st.fixed_dictionaries({"frame": numbers, "value": numbers}), min_size=1, max_size=3),
    st.builds(nested, st.integers(1, 45), st.integers(0, 3)),
)


def paths(obj, prefix=()):
    """Every path (tuple of keys / indices) into a loaded graph."""
    yield prefix
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from paths(v, prefix + (i,))


@st.composite
def broken_graphs(draw):
    name = draw(st.sampled_from(sorted(GRAPHS)))
    data = copy.deepcopy(GRAPHS[name])
    path = draw(st.sampled_from([p for p in paths(data) if p]))
    parent = data
    for k in path[:-1]:
        parent = parent[k]
    last = path[-1]
    how = draw(st.sampled_from(["replace", "replace", "replace", "delete", "rename", "add"]))
    if how == "replace":
        parent[last] = draw(garbage)
    elif how == "delete":
        del parent[last]
    elif how == "rename" and isinstance(parent, dict):
        parent[draw(st.one_of(st.text(max_size=12), numbers, st.none()))] = parent.pop(last)
    elif isinstance(parent, dict):
        parent[draw(st.text(max_size=12))] = draw(garbage)
    else:
        parent.append(draw(garbage))
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


@st.composite
def spliced_texts(draw):
    text = TEXTS[draw(st.sampled_from(sorted(TEXTS)))]
    at = draw(st.integers(0, len(text)))
    how = draw(st.sampled_from(["insert", "cut", "duplicate"]))
    if how == "insert":
        bit = draw(st.one_of(st.text(max_size=20), st.sampled_from(
            ["\t", ":", ": ", "- ", "&a ", "*a", "!!", "!tag ", "{", "}", "[", "]", "'", '"', "#", "|", ">",
             "<<: *a\n", "\n  ", "\n---\n", "%YAML 1.1\n", "?", ",", "\x85", "\ufeff", "1e12", ".nan"])))
        return text[:at] + bit + text[at:]
    end = draw(st.integers(at, min(len(text), at + 40)))
    return text[:at] + text[end:] if how == "cut" else text[:end] + text[at:end] + text[end:]


def loads_or_refuses(text: str, folder: Path) -> None:
    start = time.perf_counter()
    try:
        assert isinstance(parse_graph(text, file="g.yaml", path=folder / "g.yaml"), Graph)
    except SpecError as e:
        msg = str(e)
        assert msg and "\n" not in msg and len(msg) < 1000, msg
        assert msg.startswith(("g.yaml", "--set")), msg
    assert time.perf_counter() - start < PER_EXAMPLE_S


@fuzz
@given(broken_graphs())
def test_one_broken_field_is_accepted_or_refused_in_one_line(text):
    with tempfile.TemporaryDirectory() as d:
        loads_or_refuses(text, Path(d))


@fuzz
@given(spliced_texts())
def test_spliced_yaml_text_is_accepted_or_refused_in_one_line(text):
    with tempfile.TemporaryDirectory() as d:
        loads_or_refuses(text, Path(d))


@settings(max_examples=25, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(st.one_of(broken_graphs(), spliced_texts()))
def test_explain_exits_0_or_2_with_one_line(text):
    with tempfile.TemporaryDirectory() as d:
        graph = Path(d) / "g.yaml"
        graph.write_text(text, encoding="utf-8")
        err = io.StringIO()
        start = time.perf_counter()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main(["explain", str(graph), "--cache", str(Path(d) / "cache")])
        assert time.perf_counter() - start < PER_EXAMPLE_S
        assert code in (0, 2), err.getvalue()
        if code == 2:
            lines = err.getvalue().strip().splitlines()
            assert len(lines) == 1 and lines[0].startswith("mcflow: error: "), err.getvalue()
