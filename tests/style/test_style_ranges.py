"""Style ranges: every numeric param of the schema has one, it is checked everywhere, and shown."""

from __future__ import annotations

import math
import re

import pytest

from mcflow.presets import RANGES, load_style, preset_names
from mcflow.resources import data_dir
from mcflow.style import INT_LIMIT, StyleError, validate

SCHEMA = load_style("default")


def is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


NUMERIC = [(s, p, d) for s, params in SCHEMA.items() for p, d in params.items()
           if is_number(d) or (isinstance(d, list) and d and all(is_number(c) for c in d))]
IDS = [f"{s}.{p}" for s, p, _ in NUMERIC]


def fmt(x) -> str:
    return str(int(x)) if float(x).is_integer() else f"{x:g}"


def error(style: dict) -> StyleError:
    with pytest.raises(StyleError) as info:
        validate(style, SCHEMA, RANGES)
    assert "\n" not in str(info.value)
    return info.value


def test_the_schema_has_numeric_params():
    assert len(NUMERIC) >= 30


@pytest.mark.parametrize("section,param,default", NUMERIC, ids=IDS)
def test_every_numeric_style_param_has_a_range_holding_its_default(section, param, default):
    assert param in RANGES.get(section, {}), f"add {section}.{param} to mcflow.presets.RANGES"
    lo, hi = RANGES[section][param]
    assert lo < hi
    ints = is_int(default) or (isinstance(default, list) and all(is_int(c) for c in default))
    assert (is_int(lo) and is_int(hi)) == ints, "int bounds for integer params, float bounds for numbers"
    for c in default if isinstance(default, list) else [default]:
        assert lo <= c <= hi


def test_no_range_for_a_param_that_does_not_exist():
    for section, params in RANGES.items():
        for p in params:
            assert is_number(SCHEMA[section][p]) or isinstance(SCHEMA[section][p], list), f"{section}.{p}"


@pytest.mark.parametrize("name", preset_names())
def test_every_preset_lies_within_the_ranges(name):
    validate(load_style(name), SCHEMA, RANGES)


@pytest.mark.parametrize("section,param,default", NUMERIC, ids=IDS)
def test_values_outside_the_range_are_refused_with_it(section, param, default):
    lo, hi = RANGES[section][param]
    kind = "an integer" if is_int(lo) else "a number"
    for bad in (hi + max(hi - lo, 1), lo - max(hi - lo, 1)):
        value = [bad] * len(default) if isinstance(default, list) else bad
        e = error({section: {param: value}})
        each = "each component " if isinstance(default, list) else ""
        assert str(e).startswith(f"style.{section}.{param}: {each}must be {kind} in [{fmt(lo)}, {fmt(hi)}], got ")
        assert e.path == f"{section}.{param}"
    for good in (lo, hi):
        value = [good] * len(default) if isinstance(default, list) else good
        validate({section: {param: value}}, SCHEMA, RANGES)


@pytest.mark.parametrize("section,param,default", NUMERIC, ids=IDS)
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_nan_and_infinity_are_refused_for_every_numeric_style_param(section, param, default, bad):
    value = [bad] * len(default) if isinstance(default, list) else bad
    assert "NaN and infinity are not accepted" in str(error({section: {param: value}}))
    kf = [{"frame": 0, "value": default}, {"frame": 9, "value": value, "ease": "hold"}]
    e = error({section: {param: kf}})
    assert "keyframe 2" in str(e) and "not a finite number" in str(e)


def test_keyframe_values_are_range_checked():
    e = error({"streak": {"width": [{"frame": 0, "value": 2}, {"frame": 9, "value": 300}]}})
    assert str(e) == "style.streak.width: keyframe 2: must be a number in [0, 256], got 300.0"
    assert e.item == 1
    e = error({"echo": {"count": [{"frame": 0, "value": 3}, {"frame": 5, "value": 1e8, "ease": "hold"}]}})
    assert "keyframe 2: must be an integer in [0, 64], got 100000000" in str(e)


def test_whole_floats_are_integers_and_others_are_not():
    out = validate({"streak": {"duration": 1e2, "secondary": 2.0}, "echo": {"count": 3.0}}, SCHEMA, RANGES)
    assert out["streak"]["duration"] == 100 and type(out["streak"]["duration"]) is int
    assert type(out["streak"]["secondary"]) is int and type(out["echo"]["count"]) is int
    kf = validate({"echo": {"interval": [{"frame": 0.0, "value": 4}, {"frame": 1e1, "value": 6.0, "ease": "hold"}]}},
                  SCHEMA, RANGES)["echo"]["interval"]
    assert kf == [{"frame": 0, "value": 4}, {"frame": 10, "value": 6, "ease": "hold"}]
    assert all(type(k["frame"]) is int and type(k["value"]) is int for k in kf)
    assert "write a whole number" in str(error({"streak": {"duration": 12.5}}))


def test_an_integer_without_a_range_is_bounded_by_type():
    schema = {"x": {"n": 1}}
    assert validate({"x": {"n": INT_LIMIT}}, schema)["x"]["n"] == INT_LIMIT
    with pytest.raises(StyleError, match=rf"must be an integer in \[-{INT_LIMIT}, {INT_LIMIT}\]"):
        validate({"x": {"n": 10**30}}, schema)
    with pytest.raises(StyleError, match="NaN and infinity"):
        validate({"x": {"n": 1e400}}, schema)


def test_style_files_are_range_checked_at_their_line(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text("base: default\nstreak:\n  width: 3\n  secondary: 1_000_000\n", encoding="utf-8")
    with pytest.raises(StyleError) as info:
        load_style(str(path))
    assert str(info.value) == f"{path}:4: style.streak.secondary: must be an integer in [0, 16], got 1000000"
    path.write_text("ghost:\n  interval:\n    - {frame: 0, value: 2}\n    - {frame: 9, value: 0}\n", encoding="utf-8")
    with pytest.raises(StyleError) as info:
        load_style(str(path))
    assert info.value.line == 4 and "keyframe 2: must be a number in [0.015625, 1000], got 0" in str(info.value)


def test_style_files_read_numbers_as_people_write_them(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text("streak:\n  width: 1.2e1\n  duration: 2E1\n  opacity: .5\n", encoding="utf-8")
    out = validate(load_style(str(path)), SCHEMA, RANGES)["streak"]
    assert (out["width"], out["duration"], out["opacity"]) == (12.0, 20, 0.5) and type(out["duration"]) is int


@pytest.mark.parametrize("text, needle", [
    ("streak: !!python/name:os.system\n", "unsupported YAML tag '!!python/name:os.system'"),
    ("a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\n" + "".join(
        f"{c}: &{c} [{', '.join(['*' + p] * 10)}]\n" for p, c in zip("abcdef", "bcdefg")),
     "expands to more than"),
    ("streak:\n  width: 3\n  width: 4\n", "'width' is given twice"),
])
def test_style_files_are_read_safely(tmp_path, text, needle):
    path = tmp_path / "mine.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(StyleError, match=re.escape(needle)):
        load_style(str(path))


def test_a_folder_is_not_a_style_file(tmp_path):
    (tmp_path / "dir.yaml").mkdir()
    with pytest.raises(StyleError, match="is a folder"):
        load_style("dir.yaml", relative_to=tmp_path)


def test_readme_shows_every_range():
    text = (data_dir("styles") / "README.md").read_text(encoding="utf-8")
    for section, param, default in NUMERIC:
        lo, hi = RANGES[section][param]
        shown = f"[{fmt(lo)}, {fmt(hi)}]"
        row = re.search(rf"^\| `{section}\.{param}` \| `[^|]*` \| ([^|]*) \|", text, re.M)
        assert row, f"styles/README.md has no row for {section}.{param}"
        assert row.group(1).strip() == (f"each in {shown}" if isinstance(default, list) else shown), row.group(0)


def test_keyframe_lists_are_bounded():
    from mcflow.style import MAX_KEYFRAMES

    ok = [{"frame": i, "value": 1.0} for i in range(MAX_KEYFRAMES)]
    assert len(validate({"streak": {"width": ok}}, SCHEMA, RANGES)["streak"]["width"]) == MAX_KEYFRAMES
    e = error({"streak": {"width": ok + [{"frame": MAX_KEYFRAMES, "value": 1.0}]}})
    assert f"{MAX_KEYFRAMES + 1} keyframes; a param takes at most {MAX_KEYFRAMES}" in str(e)
    e = error({"streak": {"width": [{"frame": 10**10, "value": 1.0}]}})
    assert "keyframe frames lie within -1000000000..1000000000" in str(e)


def test_base_chains_are_bounded(tmp_path):
    from mcflow.presets import MAX_BASES

    for i in range(MAX_BASES + 5):
        (tmp_path / f"s{i}.yaml").write_text(f"base: s{i + 1}.yaml\n" if i < MAX_BASES + 4 else "streak: {}\n")
    assert load_style("s5.yaml", relative_to=tmp_path) == {"streak": {}}
    with pytest.raises(StyleError, match=f"more than {MAX_BASES} base: files"):
        load_style("s0.yaml", relative_to=tmp_path)
