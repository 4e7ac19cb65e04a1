"""Hypothesis properties of keyframe interpolation, resolve and changed_frames."""

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from mcflow.style import (changed_frames, frame_ranges, is_keyframes, resolve, validate,
                          value_at)

# Per-test settings (not a global profile) so other test folders keep their own.
prop = settings(deadline=None, max_examples=150)

numbers = st.one_of(st.integers(-10_000, 10_000),
                    st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False))


@st.composite
def keyframes(draw, values=numbers, eases=("linear", "smooth", "hold")):
    frames = sorted(draw(st.sets(st.integers(-50, 300), min_size=1, max_size=6)))
    out = []
    for f in frames:
        k = {"frame": f, "value": draw(values)}
        # no ease key means linear
        ease = draw(st.sampled_from(((None,) if "linear" in eases else ()) + tuple(eases)))
        if ease is not None:
            k["ease"] = ease
        out.append(k)
    return out


colours = st.lists(st.floats(0, 1), min_size=3, max_size=3)


@prop
@given(keyframes(eases=("linear", "smooth")), st.integers(-100, 400))
def test_linear_and_smooth_stay_within_keyframe_range(kf, t):
    v = value_at(kf, t)
    values = [k["value"] for k in kf]
    assert min(values) <= v <= max(values)
    assert math.isfinite(v)
    if len(kf) > 1:  # at least one interpolating segment: always a float, at every frame
        assert type(v) is float


@prop
@given(keyframes(eases=("linear", "smooth")), st.integers(-100, 400))
def test_value_lies_between_its_segment_ends(kf, t):
    frames = [k["frame"] for k in kf]
    before = [k for k in kf if k["frame"] <= t] or kf[:1]
    after = [k for k in kf if k["frame"] >= t] or kf[-1:]
    a, b = before[-1]["value"], after[0]["value"]
    assert min(a, b) <= value_at(kf, t) <= max(a, b)
    assert frames == sorted(frames)


@prop
@given(keyframes(values=colours), st.integers(-100, 400))
def test_colours_stay_in_gamut(kf, t):
    c = value_at(kf, t)
    assert len(c) == 3 and all(0.0 <= x <= 1.0 for x in c)


@prop
@given(keyframes())
def test_value_at_a_keyframe_frame_is_its_value(kf):
    for k in kf:
        assert value_at(kf, k["frame"]) == k["value"]


@prop
@given(keyframes(values=colours))
def test_colour_at_a_keyframe_frame_is_its_value(kf):
    for k in kf:
        assert value_at(kf, k["frame"]) == k["value"]


@prop
@given(keyframes(eases=("hold",)), st.integers(-100, 400))
def test_hold_only_takes_keyframe_values(kf, t):
    assert value_at(kf, t) in [k["value"] for k in kf]


@prop
@given(st.dictionaries(st.sampled_from(["streak", "ghost", "echo"]),
                       st.dictionaries(st.sampled_from(["width", "opacity", "color", "mode"]),
                                       st.one_of(numbers, colours, st.sampled_from(["a", "b"]),
                                                 keyframes(), keyframes(values=colours)),
                                       max_size=4),
                       max_size=3),
       st.integers(-100, 400))
def test_resolve_leaves_no_keyframes(style, t):
    r = resolve(style, t)
    assert r.keys() == style.keys()
    for section, params in r.items():
        assert params.keys() == style[section].keys()
        for v in params.values():
            assert not is_keyframes(v)
            assert not (isinstance(v, list) and any(isinstance(c, dict) for c in v))


@prop
@given(keyframes(), keyframes())
def test_changed_frames_matches_pointwise_comparison(old, new):
    frames = range(-60, 320)
    changed = changed_frames(old, new, frames)
    assert changed == [t for t in frames if value_at(old, t) != value_at(new, t)]
    assert [f for a, b in frame_ranges(changed) for f in range(a, b + 1)] == changed


@prop
@given(keyframes(values=st.integers(0, 100)))
def test_validate_then_resolve_keeps_float_params_float(kf):
    schema = {"streak": {"width": 6.0}}
    style = validate({"streak": {"width": kf}}, schema)
    assert all(type(resolve(style, t)["streak"]["width"]) is float for t in (-60, 0, 150, 400))
