"""Value encoding: round trips, determinism, and refusing unsafe content."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from mcflow.engine.codec import CodecError, decode, encode
from mcflow.engine.frames import StoredFrames


def test_round_trip_of_nested_values():
    v = {"a": np.arange(12, dtype=np.int16).reshape(3, 4), "b": (1, 2.5, "x"), "c": [None, True],
         "d": {3: "int key"}, "e": Fraction(30000, 1001), "f": np.zeros((0, 2), np.float32),
         "__odd": 1}
    out = decode(encode(v))
    assert np.array_equal(out["a"], v["a"]) and out["a"].dtype == np.int16
    assert out["b"] == (1, 2.5, "x") and out["c"] == [None, True] and out["d"] == {3: "int key"}
    assert out["e"] == Fraction(30000, 1001) and out["f"].shape == (0, 2) and out["__odd"] == 1


def test_dataclass_round_trip_and_determinism():
    s = StoredFrames(info={"fps": "30/1"}, digests=("ab", "cd"), sizes=(1, 2))
    assert decode(encode(s)) == s
    assert encode({"x": 1, "y": 2}) == encode({"y": 2, "x": 1})


def test_refuses_foreign_types_and_bad_bytes():
    class Foreign:
        pass

    with pytest.raises(CodecError):
        encode(Foreign())
    with pytest.raises(CodecError):
        encode(np.array([object()]))
    with pytest.raises(CodecError, match="magic"):
        decode(b"pickle!" * 4)
    # a header naming a type outside mcflow is refused, never imported
    import json
    import struct

    header = json.dumps({"tree": {"__dc__": "subprocess:Popen", "fields": {}}, "arrays": []}).encode()
    raw = b"MCFV1\n" + struct.pack("<Q", len(header)) + header
    with pytest.raises(CodecError, match="not an mcflow type"):
        decode(raw)
