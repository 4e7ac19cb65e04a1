"""Canonical hashing: pinned digests, canonical forms, arrays."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mcflow.hashing import hash_bytes, hash_path, hash_struct

GOLDEN = [
    (None, "5d9d3974d3d519405bfdaaaa75028ef3"),
    (True, "3440699f919b86c6102e0e54c8216021"),
    (1, "c87993df95c424040800df324a85f89f"),
    (1.0, "2a5e948d1784d62cbe91062f3b9220e7"),
    ("1", "ca7793f495a86f9782d7fda93f8ea042"),
    ([1, 2, "a"], "70554d023a1971f7c53e75ddf2972c87"),
    ({"b": 1, "a": [1.5, None]}, "04aeaf9c8a1767b5624ac96bc9870e5f"),
    (b"ab", "3dd1ef17037935b76a13ed8bce43e3bc"),
]


@pytest.mark.parametrize("value,digest", GOLDEN)
def test_golden_digests(value, digest):
    assert hash_struct(value) == digest


def test_golden_array_digest():
    a = np.arange(6, dtype=np.float32).reshape(2, 3)
    assert hash_struct(a) == "659c77a0d3a98c9a2101902c194b32ae"
    assert hash_struct(np.asfortranarray(a)) == hash_struct(a), "memory layout must not matter"
    assert hash_struct(a.astype(">f4")) == hash_struct(a), "byte order must not matter"
    assert hash_struct(a.astype(np.float64)) != hash_struct(a), "dtype matters"
    assert hash_struct(a.reshape(3, 2)) != hash_struct(a), "shape matters"


def test_types_are_distinguished():
    digests = {hash_struct(v) for v in (1, 1.0, "1", True, [1], None, b"1")}
    assert len(digests) == 7


def test_dict_order_and_negative_zero():
    assert hash_struct({"a": 1, "b": 2}) == hash_struct({"b": 2, "a": 1})
    assert hash_struct(-0.0) == hash_struct(0.0)
    assert hash_struct(float("nan")) == hash_struct(float("nan"))


def test_dataclass_and_custom_hash():
    @dataclasses.dataclass(frozen=True)
    class P:
        x: int
        y: list

    assert hash_struct(P(1, [2])) == hash_struct(P(1, [2]))
    assert hash_struct(P(1, [2])) != hash_struct(P(1, [3]))

    class Custom:
        def __mcflow_hash__(self):
            return ["custom", 1]

    assert hash_struct(Custom()) == hash_struct(Custom())


def test_unhashable_type_is_an_error():
    with pytest.raises(TypeError, match="cannot hash"):
        hash_struct(object())
    with pytest.raises(TypeError, match="objects"):
        hash_struct(np.array([object()]))


def test_hash_path_folder_depends_on_names_and_contents(tmp_path):
    (tmp_path / "a.png").write_bytes(b"1")
    (tmp_path / "b.png").write_bytes(b"2")
    h1 = hash_path(tmp_path)
    (tmp_path / "b.png").write_bytes(b"3")
    assert hash_path(tmp_path) != h1
    assert hash_path(tmp_path / "a.png") == hash_bytes(b"1")


json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(),
    lambda c: st.lists(c, max_size=4) | st.dictionaries(st.text(max_size=5), c, max_size=4),
    max_leaves=20,
)


@given(json_values)
def test_hash_is_deterministic_and_order_free(v):
    assert hash_struct(v) == hash_struct(v)
    if isinstance(v, dict):
        assert hash_struct(dict(reversed(list(v.items())))) == hash_struct(v)


@given(st.lists(st.integers(), min_size=1, max_size=8), st.lists(st.integers(), min_size=1, max_size=8))
def test_different_lists_hash_differently(a, b):
    if a != b:
        assert hash_struct(a) != hash_struct(b)
