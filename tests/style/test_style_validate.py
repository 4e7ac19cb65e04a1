"""validate, merge and set_value: defaults, coercion, and each error's message."""

import pytest

from mcflow.style import StyleError, merge, set_value, validate

SCHEMA = {
    "streak": {"width": 6.0, "duration": 12, "color": [1.0, 1.0, 1.0], "opacity": 0.8},
    "ghost": {"enabled": True, "interval": 6, "opacity": 0.5},
    "deform": {"mode": "none", "squash": 0.5},
}


def error(style, schema=SCHEMA) -> StyleError:
    with pytest.raises(StyleError) as info:
        validate(style, schema)
    assert "\n" not in str(info.value)
    return info.value


def test_defaults_filled_and_ints_become_floats():
    out = validate({"streak": {"width": 4, "color": [1, 0, 0]}}, SCHEMA)
    assert out["streak"] == {"width": 4.0, "duration": 12, "color": [1.0, 0.0, 0.0],
                             "opacity": 0.8}
    assert type(out["streak"]["width"]) is float
    assert out["ghost"] == SCHEMA["ghost"] and out["deform"] == SCHEMA["deform"]
    assert out["streak"]["color"] is not SCHEMA["streak"]["color"]


def test_keyframes_are_checked_and_normalised():
    style = {"streak": {"width": [{"frame": 0, "value": 2}, {"frame": 90, "value": 8,
                                                               "ease": "smooth"}]}}
    out = validate(style, SCHEMA)
    assert out["streak"]["width"] == [{"frame": 0, "value": 2.0},
                                      {"frame": 90, "value": 8.0, "ease": "smooth"}]
    assert all(type(k["value"]) is float for k in out["streak"]["width"])
    assert style["streak"]["width"][0]["value"] == 2  # input untouched
    held = {"ghost": {"interval": [{"frame": 0, "value": 6}, {"frame": 9, "value": 2,
                                                               "ease": "hold"}]}}
    assert validate(held, SCHEMA)["ghost"]["interval"][1]["value"] == 2


def test_unknown_section_suggests():
    e = error({"streek": {"width": 3.0}})
    assert e.path == "streek"
    assert "unknown style section 'streek' (did you mean 'streak'?)" in str(e)
    assert "sections are: streak, ghost, deform" in str(e)


def test_unknown_param_suggests():
    e = error({"streak": {"widht": 3.0}})
    assert str(e).startswith("style.streak.widht: unknown parameter 'widht' in section 'streak'")
    assert "did you mean 'width'?" in str(e)
    assert "its parameters are: width, duration, color, opacity" in str(e)


def test_unknown_param_found_in_another_section():
    e = error({"streak": {"enabled": False}})
    assert "did you mean 'ghost.enabled'?" in str(e)


@pytest.mark.parametrize("section, param, value, needle", [
    ("streak", "width", "wide", "expected a number (default 6.0), got 'wide'"),
    ("streak", "width", True, "expected a number (default 6.0), got True"),
    ("streak", "duration", 12.5,
     "expected an integer (default 12), got 12.5; write a whole number"),
    ("streak", "color", [1.0, 0.0], "expected a list of 3 numbers (default [1.0, 1.0, 1.0]), "
                                    "got [1.0, 0.0]"),
    ("streak", "color", "red", "expected a list of 3 numbers"),
    ("ghost", "enabled", 1, "expected true or false (default True), got 1"),
    ("deform", "mode", False, "expected a string (default 'none'), got False; YAML reads bare"),
    ("streak", "opacity", float("inf"), "expected a number (default 0.8), got inf"),
])
def test_wrong_type(section, param, value, needle):
    e = error({section: {param: value}})
    assert e.path == f"{section}.{param}"
    assert needle in str(e)
    assert str(e).startswith(f"style.{section}.{param}: ")


def test_bad_keyframes_in_validate():
    e = error({"streak": {"width": [{"frame": 10, "value": 1.0}, {"frame": 5, "value": 2.0}]}})
    assert "keyframe 2: frame 5 is not after frame 10" in str(e)
    e = error({"streak": {"width": [{"frame": 0, "value": 1.0}, {"frame": 5, "value": "x"}]}})
    assert "value 'x' is a string but keyframe 1 is a number" in str(e)
    e = error({"streak": {"color": [{"frame": 0, "value": [1, 0, 0, 1]}]}})
    assert "keyframe 1: expected a list of 3 numbers" in str(e)
    e = error({"streak": {"width": [{"frame": 0, "value": 1.0, "ease": "cubic"}]}})
    assert "unknown ease 'cubic'" in str(e)
    # an integer param cannot be interpolated, only held
    e = error({"ghost": {"interval": [{"frame": 0, "value": 6}, {"frame": 9, "value": 2}]}})
    assert str(e) == ("style.ghost.interval: takes whole numbers, so its keyframes cannot be "
                      "interpolated; add ease: hold to every keyframe after the first")


def test_section_must_be_a_mapping():
    e = error({"streak": 4})
    assert "section 'streak' must be a mapping of parameters" in str(e)
    assert validate({"streak": None}, SCHEMA)["streak"]["width"] == 6.0


def test_none_default_accepts_any_plain_value():
    schema = {"x": {"anything": None}}
    assert validate({"x": {"anything": [1, 2]}}, schema) == {"x": {"anything": [1, 2]}}
    with pytest.raises(StyleError, match="is not a style value"):
        validate({"x": {"anything": {"a": 1}}}, schema)


def test_merge_is_deep_and_pure():
    base = {"streak": {"width": 6.0, "color": [1.0, 1.0, 1.0]}, "ghost": {"enabled": True}}
    over = {"streak": {"width": 3.0}, "echo": {"count": 2}}
    out = merge(base, over)
    assert out == {"streak": {"width": 3.0, "color": [1.0, 1.0, 1.0]},
                   "ghost": {"enabled": True}, "echo": {"count": 2}}
    out["streak"]["color"][0] = 0.0
    out["echo"]["count"] = 9
    assert base["streak"]["color"] == [1.0, 1.0, 1.0] and over["echo"]["count"] == 2
    assert base["streak"]["width"] == 6.0


def test_set_value():
    style = {"streak": {"width": 6.0}}
    out = set_value(style, "streak.width", 6)
    assert out == {"streak": {"width": 6}} and style == {"streak": {"width": 6.0}}
    out = set_value(out, "ghost.opacity", [{"frame": 0, "value": 0.0}, {"frame": 9, "value": 1.0}])
    assert out["ghost"]["opacity"][1]["value"] == 1.0 and "ghost" not in style
    assert validate(out, SCHEMA)["streak"]["width"] == 6.0
    for bad in ("width", "streak.width.x", "streak.", ".width"):
        with pytest.raises(StyleError, match="is not section.param; write e.g. --set style.streak"):
            set_value(style, bad, 1)
    with pytest.raises(StyleError, match=r"style\.streak\.width: keyframe 1 has no 'value'"):
        set_value(style, "streak.width", [{"frame": 0}])
