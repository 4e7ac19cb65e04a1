"""Keyframe evaluation: every ease at known frames, hold, ends, colours, types, bad keyframes."""

import pytest

from mcflow.style import (StyleError, check_keyframes, is_keyframes, is_time_varying, resolve,
                          value_at)


def smoothstep(u):
    return 3 * u**2 - 2 * u**3


LINEAR = [{"frame": 0, "value": 2}, {"frame": 90, "value": 8}]
SMOOTH = [{"frame": 0, "value": 2}, {"frame": 90, "value": 8, "ease": "smooth"}]
HOLD = [{"frame": 0, "value": 2}, {"frame": 90, "value": 8, "ease": "hold"}]


def test_linear_values():
    assert value_at(LINEAR, 45) == 5.0
    assert value_at(LINEAR, 30) == pytest.approx(4.0, abs=1e-12)
    assert value_at(LINEAR, 9) == pytest.approx(2.6, abs=1e-12)
    assert value_at(LINEAR, 89) == pytest.approx(2 + 6 * 89 / 90, abs=1e-12)


def test_smooth_values():
    assert value_at(SMOOTH, 45) == pytest.approx(5.0, abs=1e-12)
    assert value_at(SMOOTH, 30) == pytest.approx(2 + 6 * smoothstep(1 / 3), abs=1e-12)
    assert value_at(SMOOTH, 30) == pytest.approx(2 + 6 * 7 / 27, abs=1e-12)
    assert value_at(SMOOTH, 60) == pytest.approx(2 + 6 * 20 / 27, abs=1e-12)
    # smooth starts slower than linear and ends faster
    assert value_at(SMOOTH, 10) < value_at(LINEAR, 10)
    assert value_at(SMOOTH, 80) > value_at(LINEAR, 80)


def test_hold_keeps_previous_value_until_the_keyframe():
    assert [value_at(HOLD, t) for t in (0, 1, 45, 89)] == [2, 2, 2, 2]
    assert value_at(HOLD, 90) == 8
    assert value_at(HOLD, 200) == 8


def test_before_first_and_after_last():
    kf = [{"frame": 10, "value": 1.5}, {"frame": 20, "value": 3.5}]
    assert value_at(kf, -5) == 1.5
    assert value_at(kf, 0) == 1.5
    assert value_at(kf, 10) == 1.5
    assert value_at(kf, 15) == 2.5
    assert value_at(kf, 20) == 3.5
    assert value_at(kf, 10_000) == 3.5


def test_ease_belongs_to_the_segment_ending_at_its_keyframe():
    kf = [{"frame": 0, "value": 0.0},
          {"frame": 10, "value": 10.0, "ease": "hold"},
          {"frame": 20, "value": 0.0},
          {"frame": 40, "value": 6.0, "ease": "smooth"}]
    assert value_at(kf, 5) == 0.0          # hold segment 0..10
    assert value_at(kf, 10) == 10.0
    assert value_at(kf, 15) == 5.0         # linear segment 10..20
    assert value_at(kf, 25) == pytest.approx(6 * smoothstep(0.25), abs=1e-12)
    assert value_at(kf, 40) == 6.0


def test_colours_interpolate_component_wise():
    kf = [{"frame": 0, "value": [1.0, 0.0, 0.2]},
          {"frame": 10, "value": [0.0, 1.0, 0.2]}]
    assert value_at(kf, 5) == [0.5, 0.5, 0.2]
    assert value_at(kf, 2) == pytest.approx([0.8, 0.2, 0.2], abs=1e-12)
    rgba = [{"frame": 0, "value": [0, 0, 0, 0]},
            {"frame": 4, "value": [1, 1, 1, 1], "ease": "smooth"}]
    assert value_at(rgba, 1) == pytest.approx([smoothstep(0.25)] * 4, abs=1e-12)
    assert value_at(rgba, 9) == [1.0, 1.0, 1.0, 1.0]


def test_result_types():
    # numeric keyframes give floats at every frame, even at keyframes and outside the range
    assert all(type(value_at(LINEAR, t)) is float for t in (-1, 0, 45, 90, 91))
    # all-int values with only hold segments stay ints
    assert all(type(value_at(HOLD, t)) is int for t in (-1, 0, 45, 90, 91))
    single = [{"frame": 3, "value": 7}]
    assert value_at(single, 0) == 7 and type(value_at(single, 0)) is int
    ints = [{"frame": 0, "value": [1, 2]}, {"frame": 4, "value": [3, 4], "ease": "hold"}]
    assert value_at(ints, 2) == [1, 2] and all(type(c) is int for c in value_at(ints, 2))


def test_bools_and_strings_step():
    modes = [{"frame": 0, "value": "none"}, {"frame": 30, "value": "squash"},
             {"frame": 60, "value": "drag", "ease": "hold"}]
    assert [value_at(modes, t) for t in (0, 29, 30, 59, 60, 99)] == \
        ["none", "none", "squash", "squash", "drag", "drag"]
    flags = [{"frame": 0, "value": False}, {"frame": 10, "value": True}]
    assert value_at(flags, 9) is False and value_at(flags, 10) is True


def test_plain_values_are_returned_unchanged():
    colour = [0.1, 0.2, 0.3]
    assert value_at(colour, 12) is colour
    assert value_at(4, 0) == 4 and type(value_at(4, 0)) is int
    assert value_at("squash", 5) == "squash"


def test_resolve_evaluates_every_keyframed_value():
    style = {"streak": {"width": SMOOTH, "color": [1.0, 0.5, 0.0], "secondary": 2},
             "deform": {"mode": "squash"}}
    r = resolve(style, 30)
    assert r == {"streak": {"width": pytest.approx(2 + 6 * 7 / 27), "color": [1.0, 0.5, 0.0],
                            "secondary": 2}, "deform": {"mode": "squash"}}
    r["streak"]["color"][0] = 0.0
    assert style["streak"]["color"][0] == 1.0  # a copy, not a view
    assert style["streak"]["width"] is SMOOTH


def test_is_keyframes_and_time_varying():
    assert is_keyframes(LINEAR)
    assert not is_keyframes([])
    assert not is_keyframes([1.0, 0.0, 0.0])
    assert not is_keyframes([{"frame": 0}])
    assert is_time_varying(LINEAR)
    assert not is_time_varying([{"frame": 0, "value": 3}, {"frame": 9, "value": 3.0}])
    assert not is_time_varying(5.0)
    assert is_time_varying([{"frame": 0, "value": [1, 0]}, {"frame": 9, "value": [1, 1]}])


@pytest.mark.parametrize("keyframes, needle", [
    ([], "non-empty list"),
    ([{"frame": 0, "value": 1}, 3], "keyframe 2 is 3, not a mapping"),
    ([{"frame": 0.5, "value": 1}], "frame must be an integer frame index, got 0.5"),
    ([{"frame": True, "value": 1}], "frame must be an integer"),
    ([{"frame": 0, "value": 1}, {"frame": 0, "value": 2}], "frame 0 is not after frame 0"),
    ([{"frame": 9, "value": 1}, {"frame": 3, "value": 2}], "frame 3 is not after frame 9"),
    ([{"frame": 0, "value": 1, "eas": "hold"}], "unknown key 'eas' (did you mean 'ease'?)"),
    ([{"frame": 0, "vlue": 1}], "unknown key 'vlue' (did you mean 'value'?)"),
    ([{"frame": 0}], "keyframe 1 has no 'value'"),
    ([{"value": 0}], "keyframe 1 has no 'frame'"),
    ([{"frame": 0, "value": 1}, {"frame": 5, "value": 2, "ease": "smoth"}],
     "unknown ease 'smoth' (did you mean 'smooth'?)"),
    ([{"frame": 0, "value": 1}, {"frame": 5, "value": "2"}],
     "value '2' is a string but keyframe 1 is a number"),
    ([{"frame": 0, "value": 1}, {"frame": 5, "value": True}],
     "value True is true/false but keyframe 1 is a number"),
    ([{"frame": 0, "value": [1, 0, 0]}, {"frame": 5, "value": [1, 0]}],
     "is a list of 2 numbers but keyframe 1 is a list of 3 numbers"),
    ([{"frame": 0, "value": {"a": 1}}], "cannot be keyframed"),
    ([{"frame": 0, "value": float("nan")}], "not a finite number"),
    ([{"frame": 0, "value": "none"}, {"frame": 5, "value": "drag", "ease": "smooth"}],
     "a string values cannot be interpolated with ease smooth; use ease: hold"),
])
def test_bad_keyframes(keyframes, needle):
    with pytest.raises(StyleError) as info:
        check_keyframes(keyframes, "streak.width")
    assert needle in str(info.value)
    assert str(info.value).startswith("style.streak.width: ")
    assert info.value.path == "streak.width"
    assert "\n" not in str(info.value)


def test_value_at_rejects_malformed_keyframes():
    with pytest.raises(StyleError, match="frame 3 is not after frame 9"):
        value_at([{"frame": 9, "value": 1}, {"frame": 3, "value": 2}], 5)
    with pytest.raises(StyleError, match=r"style\.ghost\.opacity: keyframe 1 has no 'value'"):
        resolve({"ghost": {"opacity": [{"frame": 0}]}}, 0)
