"""Stored frames: every kind round-trips exactly; cue layers keep only the box round their pixels."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mcflow.engine.frames import decode_frame, encode_frame


@st.composite
def layers(draw):
    h, w = draw(st.integers(1, 40)), draw(st.integers(1, 40))
    a = np.zeros((h, w, 4), np.uint8)
    for _ in range(draw(st.integers(0, 4))):
        y, x = draw(st.integers(0, h - 1)), draw(st.integers(0, w - 1))
        c = draw(st.integers(0, 3))
        a[y:y + draw(st.integers(1, 5)), x:x + draw(st.integers(1, 5)), c] = draw(st.integers(1, 255))
    return a


@settings(max_examples=200, deadline=None)
@given(layers())
def test_a_layer_round_trips_exactly(a):
    b = decode_frame(encode_frame(a))
    assert b.dtype == np.uint8 and b.shape == a.shape and np.array_equal(a, b)


@pytest.mark.parametrize("shape", [(5, 7), (5, 7, 3), (6, 4, 4)])
def test_every_kind_round_trips(shape):
    a = np.random.default_rng(1).integers(0, 256, shape, dtype=np.uint8)
    b = decode_frame(encode_frame(a))
    assert np.array_equal(a, b) and b.flags.writeable


def test_a_sparse_layer_is_stored_as_its_box():
    a = np.zeros((720, 1280, 4), np.uint8)
    a[300:340, 600:700] = 200
    blob = encode_frame(a)
    assert blob[:5] == b"MCFR2" and len(blob) < 2000
    assert np.array_equal(decode_frame(blob), a)
    empty = encode_frame(np.zeros((720, 1280, 4), np.uint8))
    assert len(empty) < 64 and not decode_frame(empty).any()
    assert encode_frame(a) == blob     # deterministic


def test_damaged_blobs_are_refused():
    a = np.zeros((10, 10, 4), np.uint8)
    a[2:4, 3:5] = 9
    blob = bytearray(encode_frame(a))
    bad = bytes(blob[:14]) + (100).to_bytes(4, "little") + bytes(blob[18:])   # top beyond the frame
    with pytest.raises(ValueError, match="damaged"):
        decode_frame(bad)
    with pytest.raises(ValueError, match="damaged"):
        decode_frame(bytes(blob[:-3]))
    with pytest.raises(ValueError, match="not a stored frame"):
        decode_frame(b"MCFR9" + bytes(blob[5:]))


def test_frames_stored_by_earlier_versions_still_decode():
    import struct
    import zlib

    a = np.random.default_rng(2).integers(0, 256, (6, 5, 3), dtype=np.uint8)
    old = b"MCFR1" + struct.pack("<IIB", 6, 5, 3) + zlib.compress(a.tobytes(), 1)
    assert np.array_equal(decode_frame(old), a)
    assert encode_frame(a)[:5] == b"MCFR3"
