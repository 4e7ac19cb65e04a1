"""draw_cues reads back only the box its cues can touch: every lit pixel of a full readback lies in it."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mcflow.cues.streaks import Polylines
from mcflow.render.cues import _drawn_box
from mcflow.render.layer import CueLayer

W, H = 96, 64


@st.composite
def cues(draw):
    k = draw(st.integers(0, 6))
    centers = np.array([[draw(st.floats(-10, W + 10)), draw(st.floats(-10, H + 10))] for _ in range(k)],
                       np.float32).reshape(-1, 2)
    radii = np.array([draw(st.floats(0.3, 12)) for _ in range(k)], np.float32)
    lines = Polylines()
    for _ in range(draw(st.integers(0, 3))):
        n = draw(st.integers(2, 5))
        pts = np.array([[draw(st.floats(-5, W + 5)), draw(st.floats(-5, H + 5))] for _ in range(n)], np.float32)
        lines.add(pts, np.ones((n, 4), np.float32), draw(st.floats(0.5, 6)), draw(st.booleans()))
    return lines, (centers, radii, np.ones((k, 4), np.float32))


@pytest.mark.gl
@settings(max_examples=60, deadline=None)
@given(cues())
def test_every_lit_pixel_lies_in_the_drawn_box(gl_context, case):
    lines, discs = case
    with CueLayer(W, H, ctx=gl_context) as layer:
        layer.clear()
        packed = lines.packed()
        layer.lines(*packed)
        layer.discs(*discs, blend="max")
        full = layer.read()
        box = _drawn_box(packed, discs, W, H)
        boxed = layer.read_box(box)
    assert np.array_equal(full, boxed)
    assert gl_context.error == "GL_NO_ERROR"
