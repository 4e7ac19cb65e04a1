"""The budget guard: absurd declared work is refused when a graph loads, with the numbers."""

from __future__ import annotations

from pathlib import Path

import pytest

from mcflow import budget
from mcflow.presets import RANGES, load_style, preset_names
from mcflow.resources import data_dir
from mcflow import load_graph
from mcflow.spec import SpecError
from mcflow import spec as _spec
from mcflow.nodes import all_ops
from mcflow.style import validate

from .wiring import CUES


def parse_graph(text, **kw):
    """The spec's parse_graph over every registered op."""
    return _spec.parse_graph(text, ops=all_ops(), **kw)



def refused(text: str, tmp_path: Path, sets=()) -> str:
    with pytest.raises(SpecError) as info:
        parse_graph(text, file="g.yaml", path=tmp_path / "g.yaml", overrides=sets)
    assert "\n" not in str(info.value)
    return str(info.value)


def test_a_frame_too_big_to_allocate(tmp_path):
    msg = refused("mcflow: 1\nnodes:\n  s: {op: solid, params: {width: 16384, height: 16384}}\n", tmp_path)
    assert msg == ("g.yaml:3: node 's': one 16384x16384 frame is 268 million pixels; mcflow handles at most "
                   "67 million (8192x8192) per frame: lower width or height")
    parse_graph("mcflow: 1\nnodes:\n  s: {op: solid, params: {width: 8192, height: 8192}}\n",
                file="g.yaml", path=tmp_path / "g.yaml")


def test_a_clip_too_long_to_process(tmp_path):
    msg = refused("mcflow: 1\nnodes:\n  s: {op: synthetic, params: {width: 4096, height: 4096, frames: 100000}}\n",
                  tmp_path)
    assert "node 's': 100000 frames of 4096x4096 are 1.7e+12 pixels; mcflow processes at most 3e+10" in msg
    assert "lower frames, width or height" in msg
    # the whole frame range is fine at the demo's size
    parse_graph("mcflow: 1\nnodes:\n  s: {op: synthetic, params: {frames: 100000}}\n",
                file="g.yaml", path=tmp_path / "g.yaml")


def test_set_values_count_too(tmp_path):
    msg = refused("mcflow: 1\nnodes:\n  s: {op: solid, params: {frames: 100000}}\n", tmp_path,
                  ["s.width=8192", "s.height=8000"])
    assert "100000 frames of 8192x8000" in msg


def test_too_many_streak_discs(tmp_path):
    text = ("mcflow: 1\nstyle: {base: default, streak: {duration: 1000, spacing: 0.25, secondary: 16}}\n"
            "nodes:\n" + CUES)
    msg = refused(text, tmp_path)
    assert msg.startswith("g.yaml:2: a streak would lay 68000 discs per px/frame of motion (streak.duration 1000 / "
                          "streak.spacing 0.25 x (1 + streak.secondary 16)); at most 5000")


def test_the_worst_keyframe_counts(tmp_path):
    text = ("mcflow: 1\nstyle:\n  base: default\n  streak:\n"
            "    spacing: [{frame: 0, value: 2}, {frame: 50, value: 0.25}]\n"
            "    duration: [{frame: 0, value: 10}, {frame: 90, value: 400, ease: hold}]\n"
            "    secondary: [{frame: 0, value: 3}, {frame: 10, value: 0, ease: hold}]\n"
            "  ghost: {enabled: false}\nnodes:\n" + CUES)
    assert "6400 discs" in refused(text, tmp_path)


def test_too_many_ghosting_lines(tmp_path):
    text = "mcflow: 1\nstyle: {base: default, ghost: {enabled: true, interval: 0.02}}\nnodes:\n" + CUES
    msg = refused(text, tmp_path)
    assert "ghosting would draw 600 lines per streak (streak.duration 12 / ghost.interval 0.02)" in msg
    assert "the renderer draws at most 512" in msg
    # with ghosting off the same interval is harmless; with streaks hidden, discs are not counted
    parse_graph("mcflow: 1\nstyle: {base: default, ghost: {enabled: false, interval: 0.02}}\nnodes:\n" + CUES,
                file="g.yaml", path=tmp_path / "g.yaml")
    parse_graph("mcflow: 1\nstyle: {base: default, ghost: {enabled: false},"
                " streak: {opacity: 0, duration: 1000, spacing: 0.25, secondary: 16}}\nnodes:\n" + CUES,
                file="g.yaml", path=tmp_path / "g.yaml")


def test_set_style_edits_are_counted(tmp_path):
    msg = refused("mcflow: 1\nstyle: ghosts\nnodes:\n" + CUES, tmp_path, ["style.ghost.interval=0.03"])
    assert "ghosting would draw 600 lines" in msg


def test_a_graph_without_cues_is_not_charged_for_its_style(tmp_path):
    parse_graph("mcflow: 1\nstyle: {base: default, ghost: {interval: 0.02}}\nnodes:\n  s: {op: solid}\n",
                file="g.yaml", path=tmp_path / "g.yaml")


def test_the_bounds_match_the_renderer():
    from mcflow.cues.streaks import ghost_times

    assert len(ghost_times(10_000, 0.0, budget.MIN_INTERVAL)) == budget.MAX_GHOST_LINES
    assert ghost_times(100, 0.0, budget.MIN_INTERVAL / 4) == ghost_times(100, 0.0, budget.MIN_INTERVAL)
    assert RANGES["ghost"]["interval"][0] == budget.MIN_INTERVAL
    assert RANGES["streak"]["spacing"][0] == budget.MIN_SPACING


@pytest.mark.parametrize("name", preset_names())
def test_presets_use_a_small_part_of_the_budget(name):
    style = validate(load_style(name), load_style("default"), RANGES)
    budget.check_style(style)
    st, gh = style["streak"], style["ghost"]
    worst = budget._worst
    assert worst(st, "duration", max, 1) / worst(st, "spacing", min, 1) * (1 + worst(st, "secondary", max, 0)) \
        <= budget.MAX_STREAK_DISCS / 10
    assert worst(st, "duration", max, 1) / worst(gh, "interval", min, 1) <= budget.MAX_GHOST_LINES / 5


@pytest.mark.parametrize("path", sorted(data_dir("graphs").glob("*.yaml")), ids=lambda p: p.stem)
def test_shipped_graphs_pass(path):
    load_graph(path)
