"""Morphs between presets (mcflow.morph): the compiled keyframes give exactly the morph's value at
every frame, integers round, booleans and names switch at the midpoint, malformed morphs are refused."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mcflow import load_graph
from mcflow.keyframes import check_keyframes, value_at
from mcflow.resources import data_dir
from mcflow.morph import MorphError, compile_morph, segments_of
from mcflow.spec import SpecError, parse_graph
from mcflow.style import StyleError

SCHEMA = {"s": {"f": 1.0, "i": 3, "b": False, "n": "none", "c": [1.0, 1.0, 1.0]}}
A = {"s": {"f": 0.0, "i": 2, "b": False, "n": "none", "c": [1.0, 0.0, 0.5]}}
B = {"s": {"f": 10.0, "i": 6, "b": True, "n": "squash", "c": [0.0, 1.0, 0.5]}}
STYLES = {"a": A, "b": B}


def smooth(u):
    return u * u * (3 - 2 * u)


def morph(raw, styles=STYLES, schema=SCHEMA, fixed=frozenset()):
    segs, over = segments_of(raw)
    return compile_morph(segs, lambda ref: styles[ref], schema, over, fixed)


def test_a_number_moves_along_the_ease_and_holds_outside_the_range():
    f = morph({"from": "a", "to": "b", "frames": [10, 30], "ease": "smooth"})["s"]["f"]
    assert f == [{"frame": 10, "value": 0.0}, {"frame": 30, "value": 10.0, "ease": "smooth"}]
    assert [value_at(f, t) for t in (0, 10, 30, 99)] == [0.0, 0.0, 10.0, 10.0]
    assert value_at(f, 15) == pytest.approx(10 * smooth(0.25))


def test_integers_round_to_the_nearest_whole_number_frame_by_frame():
    i = morph({"from": "a", "to": "b", "frames": [0, 8]})["s"]["i"]   # 2 -> 6 over 8 frames, linear
    check_keyframes(i, "s.i")
    assert all(k.get("ease", "hold") == "hold" for k in i)
    assert [value_at(i, t) for t in range(10)] == [math.floor(2 + 4 * t / 8 + 0.5) for t in range(9)] + [6]
    assert all(isinstance(value_at(i, t), int) for t in range(10))


def test_booleans_and_names_switch_at_the_midpoint():
    s = morph({"from": "a", "to": "b", "frames": [10, 21], "ease": "smooth"})["s"]
    for p, (x, y) in {"b": (False, True), "n": ("none", "squash")}.items():
        assert [value_at(s[p], t) for t in (0, 15, 16, 40)] == [x, x, y, y]   # (10 + 21) / 2 = 15.5


def test_colours_move_per_component():
    c = morph({"from": "a", "to": "b", "frames": [0, 4]})["s"]["c"]
    assert value_at(c, 1) == pytest.approx([0.75, 0.25, 0.5])


def test_equal_ends_stay_plain_and_overrides_do_not_morph():
    s = morph({"from": "a", "to": "a", "frames": [0, 9]})["s"]
    assert s == A["s"]
    s = morph({"from": "a", "to": "b", "frames": [0, 9], "s": {"f": 4.0}})["s"]
    assert s["f"] == 4.0 and isinstance(s["i"], list)


def test_segments_chain_and_a_later_from_defaults_to_the_earlier_to():
    c = {"s": dict(A["s"], f=-5.0)}
    raw = [{"from": "a", "to": "b", "frames": [0, 10]}, {"to": "c", "frames": [20, 30]},
           {"from": "a", "to": "b", "frames": [30, 40]}]
    f = morph(raw, dict(STYLES, c=c))["s"]["f"]
    want = {0: 0.0, 5: 5.0, 10: 10.0, 15: 10.0, 20: 10.0, 25: 2.5, 29: -3.5, 30: 0.0, 35: 5.0, 50: 10.0}
    assert {t: value_at(f, t) for t in want} == pytest.approx(want)


def test_a_preset_with_keyframes_keeps_them_playing_inside_the_morph():
    kf = {"s": dict(A["s"], f=[{"frame": 0, "value": 0.0}, {"frame": 20, "value": 20.0}])}
    f = morph({"from": "k", "to": "b", "frames": [10, 20]}, dict(STYLES, k=kf))["s"]["f"]
    check_keyframes(f, "s.f")
    for t in range(-5, 30):
        start = min(max(t, 0), 20)
        w = min(max((t - 10) / 10, 0.0), 1.0)
        assert value_at(f, t) == pytest.approx(start + (10.0 - start) * w)


def test_a_fixed_section_refuses_to_morph_unless_set_beside_it():
    with pytest.raises(MorphError, match="chosen once for the whole clip"):
        morph({"from": "a", "to": "b", "frames": [0, 9]}, fixed=frozenset({"s"}))
    s = morph({"from": "a", "to": "b", "frames": [0, 9], "s": dict(A["s"])}, fixed=frozenset({"s"}))
    assert s == A


@pytest.mark.parametrize("raw, match", [
    ({"from": "a", "to": "b"}, "needs frames"),
    ({"from": "a", "frames": [0, 9]}, "needs to"),
    ({"to": "b", "frames": [0, 9]}, "needs from"),
    ({"from": "a", "to": "b", "frames": [9, 9]}, "first < last"),
    ({"from": "a", "to": "b", "frames": [0, 1.5]}, "frame indices"),
    ({"from": "a", "to": "b", "frames": "0-9"}, "frame indices"),
    ({"from": "a", "to": "b", "frames": [0, 9], "ease": "hold"}, "linear or smooth"),
    ({"from": "a", "to": "b", "frames": [0, 9], "eas": "smooth"}, "did you mean 'ease'"),
    ({"from": 3, "to": "b", "frames": [0, 9]}, "must name a preset"),
    ({"from": "a", "to": "b", "frames": [0, 9], "base": "ghosts"}, "no base"),
    ([], "at least one segment"),
    ([{"from": "a", "to": "b", "frames": [0, 9]}, {"to": "a", "frames": [5, 12]}], "follow one another"),
    ([{"from": "a", "to": "b", "frames": [0, 9]}, 7], "expected a mapping"),
])
def test_malformed_morphs_say_what_is_wrong(raw, match):
    with pytest.raises(MorphError, match=match):
        morph(raw)


def _plain(kind):
    return {"f": st.floats(0, 100, allow_nan=False), "i": st.integers(0, 64), "b": st.booleans(),
            "n": st.sampled_from(["none", "squash", "drag"]),
            "c": st.lists(st.floats(0, 1, allow_nan=False), min_size=3, max_size=3)}[kind]


@st.composite
def _value(draw, kind):
    if kind not in ("f", "c") or not draw(st.booleans()):
        return draw(_plain(kind))
    frames = sorted(draw(st.sets(st.integers(-20, 80), min_size=1, max_size=4)))
    return [{"frame": f, "value": draw(_plain(kind)), **({"ease": draw(st.sampled_from(["linear", "smooth"]))}
                                                          if i else {})} for i, f in enumerate(frames)]


@st.composite
def _morphs(draw):
    n = draw(st.integers(1, 3))
    cuts = sorted(draw(st.lists(st.integers(-10, 70), min_size=2 * n, max_size=2 * n)))
    segs, styles = [], {}
    for k in range(n):
        a, b = cuts[2 * k], cuts[2 * k + 1]
        if b == a:
            b = a + 1 + draw(st.integers(0, 5))
        if segs and a < segs[-1]["frames"][1]:
            a = segs[-1]["frames"][1]
            b = max(b, a + 1)
        for end in ("from", "to"):
            styles[f"{end}{k}"] = {"s": {p: draw(_value(p)) for p in SCHEMA["s"]}}
        segs.append({"from": f"from{k}", "to": f"to{k}", "frames": [a, b],
                     "ease": draw(st.sampled_from(["linear", "smooth"]))})
    return segs, styles


def _expected(segs, styles, p, t):
    """The morph's definition, written out directly."""
    k = max((i for i, s in enumerate(segs) if s["frames"][0] <= t), default=None)
    if k is None:
        return value_at(styles[segs[0]["from"]]["s"][p], t)
    (a, b), x, y = segs[k]["frames"], styles[segs[k]["from"]]["s"][p], styles[segs[k]["to"]]["s"][p]
    if t > b:
        return value_at(y, t)
    u = (t - a) / (b - a)
    w = smooth(u) if segs[k]["ease"] == "smooth" else u
    x, y = value_at(x, t), value_at(y, t)
    if p in ("b", "n"):
        return x if w < 0.5 else y
    if p == "i":
        return math.floor(x + (y - x) * w + 0.5)
    if p == "c":
        return [xc + (yc - xc) * w for xc, yc in zip(x, y)]
    return x + (y - x) * w


@settings(max_examples=150, deadline=None)
@given(_morphs())
def test_compiled_keyframes_give_the_morph_at_every_frame(case):
    segs, styles = case
    out = compile_morph(segments_of(segs)[0], lambda ref: styles[ref], SCHEMA)["s"]
    for p, v in out.items():
        if isinstance(v, list) and v and isinstance(v[0], dict):
            check_keyframes(v, f"s.{p}")
        for t in range(-15, 90):
            got, want = value_at(v, t), _expected(segs, styles, p, t)
            if p in ("f", "c"):
                assert got == pytest.approx(want, abs=1e-9), (p, t)
            else:
                assert got == want, (p, t)


GRAPH = """
mcflow: 1
style: {from: streaks, to: echoes, frames: [0, 30], ease: smooth}
nodes:
  source:   {op: synthetic, params: {scene: bounce, frames: 8}}
  camera:   {op: camera, inputs: {frames: source}}
  track:    {op: track, inputs: {frames: source, camera: camera}}
  trails:   {op: trails, inputs: {track: track}}
  sections: {op: sections, inputs: {trails: trails}}
  select:   {op: select, inputs: {sections: sections}}
  depth:    {op: depth, inputs: {track: track}}
  render:   {op: render, inputs: {frames: source, select: select, track: track, depth: depth}}
"""


def test_a_graph_morph_loads_into_keyframes_and_errors_name_the_line(tmp_path):
    from mcflow.nodes import all_ops

    g = parse_graph(GRAPH, ops=all_ops())
    assert value_at(g.style["echo"]["enabled"], 14) is False and value_at(g.style["echo"]["enabled"], 15) is True
    assert value_at(g.style["streak"]["opacity"], 30) == 0.0
    bad = GRAPH.replace("frames: [0, 30]", "frames: [30, 0]")
    with pytest.raises(SpecError, match=r"<graph>:3: .*first < last"):
        parse_graph(bad, ops=all_ops())
    bad = GRAPH.replace("to: echoes", "to: nosuchpreset")
    with pytest.raises(SpecError, match="nosuchpreset"):
        parse_graph(bad, ops=all_ops())
    listed = GRAPH.replace("style: {from: streaks, to: echoes, frames: [0, 30], ease: smooth}",
                           "style:\n  - {from: streaks, to: echoes, frames: [0, 10]}\n  - {to: blur, frames: [5, 9]}")
    with pytest.raises(SpecError, match=r"<graph>:5: morph segment 2: .*follow one another"):
        parse_graph(listed, ops=all_ops())


def test_the_shipped_morph_graph_moves_between_its_presets():
    g = load_graph(data_dir("graphs") / "morph.yaml")
    echo = g.style["echo"]
    assert value_at(echo["enabled"], 0) is False and value_at(echo["enabled"], 89) is True
    assert value_at(g.style["streak"]["opacity"], 0) > 0.5 and value_at(g.style["streak"]["opacity"], 89) == 0.0


def test_a_select_param_that_differs_between_the_ends_is_refused(tmp_path):
    from mcflow.nodes import all_ops

    (tmp_path / "picky.yaml").write_text("base: echoes\nselect: {alpha: 3.0}\n")
    text = GRAPH.replace("to: echoes", f"to: {tmp_path / 'picky.yaml'}")
    with pytest.raises((SpecError, StyleError), match="select.alpha .*chosen once for the whole clip"):
        parse_graph(text, ops=all_ops(), path=tmp_path / "g.yaml")
