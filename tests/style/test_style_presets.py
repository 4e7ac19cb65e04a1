"""Presets in styles/: loading, base: inheritance, cycles, and file/line error messages."""

import re
from pathlib import Path

import pytest

from mcflow.resources import data_dir
from mcflow.presets import load_style, preset_names
from mcflow.style import StyleError, is_time_varying, resolve, validate

REQUIRED = {"default", "streaks", "ghosts", "blur", "echoes", "squash", "drag", "sketchy", "decays"}
SECTIONS = {"streak", "ghost", "echo", "select", "smear", "deform"}


@pytest.fixture(scope="module")
def schema():
    return load_style("default")


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def test_required_presets_exist():
    assert REQUIRED <= set(preset_names())
    assert preset_names() == sorted(preset_names())


def test_default_covers_the_paper_vocabulary(schema):
    assert set(schema) == SECTIONS
    assert set(schema["streak"]) == {"width", "duration", "color", "opacity", "size_decay",
                                     "alpha_decay", "spacing", "secondary", "jitter", "fade_in", "fade_out"}
    assert set(schema["ghost"]) == {"enabled", "interval", "spacing_px", "thickness", "opacity", "decay",
                                    "speed_threshold", "color"}
    assert set(schema["echo"]) == {"enabled", "count", "interval", "spacing", "opacity", "decay", "thickness",
                                   "color"}
    assert set(schema["select"]) == {"alpha", "beta", "gamma", "delta", "zeta", "w",
                                     "lower_bound"}
    assert set(schema["deform"]) == {"squash", "v_min", "v_max", "extent", "drag_mass",
                                     "rigidity", "mode"}
    assert not any(isinstance(v, list) and v and isinstance(v[0], dict)
                   for params in schema.values() for v in params.values())


def test_every_param_of_default_is_commented():
    lines = (data_dir("styles") / "default.yaml").read_text().splitlines()
    params = [ln for ln in lines if re.match(r"^  \w+:", ln)]
    assert len(params) == sum(len(p) for p in load_style("default").values())
    for line in params:
        assert re.search(r"#\s*\S.{8,}", line), f"param line without a comment: {line!r}"


@pytest.mark.parametrize("name", sorted(set(preset_names())))
def test_every_preset_validates_against_default(name, schema):
    style = validate(load_style(name), schema)
    assert set(style) == SECTIONS
    for t in (0, 45, 200):
        r = resolve(style, t)
        assert 0.0 <= r["streak"]["opacity"] <= 1.0
        assert r["deform"]["mode"] in {"none", "squash", "drag", "inertia"}


def test_presets_say_what_they_are(schema):
    streaks = load_style("streaks")
    assert not streaks["ghost"]["enabled"] and not streaks["echo"]["enabled"]
    assert streaks["deform"]["mode"] == "none" and streaks["streak"]["opacity"] > 0
    ghosts, blur = load_style("ghosts"), load_style("blur")
    assert ghosts["ghost"]["enabled"] and blur["ghost"]["enabled"]
    assert blur["ghost"]["interval"] <= 1 < ghosts["ghost"]["interval"]
    assert blur["ghost"]["opacity"] < ghosts["ghost"]["opacity"]
    echoes = load_style("echoes")
    assert echoes["echo"]["enabled"] and echoes["echo"]["count"] >= 2
    assert load_style("squash")["deform"]["mode"] == "squash"
    assert load_style("drag")["deform"]["mode"] == "drag"
    # squash inherits from streaks, which inherits from default
    assert load_style("squash")["streak"]["duration"] == streaks["streak"]["duration"] == 15
    assert load_style("squash")["select"] == schema["select"]


def test_keyframed_preset_moves_through_parameter_space(schema):
    style = validate(load_style("streaks-to-blur"), schema)
    assert is_time_varying(style["streak"]["opacity"])
    assert resolve(style, 0)["streak"]["opacity"] == 0.85
    assert resolve(style, 90)["streak"]["opacity"] == 0.0
    assert [resolve(style, t)["ghost"]["interval"] for t in (0, 29, 30, 60, 99)] == [6, 6, 3, 1, 1]


def test_unknown_preset_lists_names():
    with pytest.raises(StyleError) as info:
        load_style("streak")
    msg = str(info.value)
    assert "no style preset named 'streak' (did you mean 'streaks'?)" in msg
    assert "presets are: " in msg and "blur" in msg and "default" in msg


def test_file_relative_to_and_base_inheritance(tmp_path):
    write(tmp_path, "mine.yaml", "base: ghosts\nstreak:\n  width: 9.5\n")
    sub = tmp_path / "sub"
    sub.mkdir()
    write(sub, "child.yaml", "base: ../mine.yaml\nghost:\n  opacity: 0.1\n")
    style = load_style("sub/child.yaml", relative_to=tmp_path)
    assert style["streak"]["width"] == 9.5
    assert style["ghost"]["opacity"] == 0.1
    assert style["ghost"]["interval"] == load_style("ghosts")["ghost"]["interval"]
    assert "base" not in style
    # relative_to may be the graph file itself
    graph = write(tmp_path, "graph.yaml", "mcflow: 1\n")
    assert load_style("mine.yaml", relative_to=graph)["streak"]["width"] == 9.5
    assert load_style(str(sub / "child.yaml"))["ghost"]["opacity"] == 0.1


def test_base_cycle_is_an_error(tmp_path):
    write(tmp_path, "a.yaml", "base: b.yaml\nstreak: {width: 1.0}\n")
    write(tmp_path, "b.yaml", "base: ./a.yaml\n")
    with pytest.raises(StyleError, match=r"inherit in a cycle \(a\.yaml -> b\.yaml -> a\.yaml\)"):
        load_style("a.yaml", relative_to=tmp_path)
    write(tmp_path, "self.yaml", "base: self.yaml\n")
    with pytest.raises(StyleError, match=r"cycle \(self\.yaml -> self\.yaml\)"):
        load_style("self.yaml", relative_to=tmp_path)


def test_missing_file(tmp_path):
    with pytest.raises(StyleError, match=r"style file '.*nope\.yaml' not found"):
        load_style("nope.yaml", relative_to=tmp_path)
    with pytest.raises(StyleError, match="for the preset write 'blur' without folder or suffix"):
        load_style("blur.yaml", relative_to=tmp_path)


@pytest.mark.parametrize("text, line, needle", [
    ("streak:\n  width: [1, 2\n", 3, "not valid YAML"),
    ("streak:\n\twidth: 3\n", 2, "not valid YAML"),
    ("- streak\n", 1, "a style file must be a mapping of sections"),
    ("streak: 4\n", 1, "section 'streak' must be a mapping of parameters"),
    ("streak:\n  width: 3\n  color: {r: 1}\n", 3,
     "style.streak.color: {'r': 1} is not a style value"),
    ("ghost:\n  opacity:\n    - {frame: 0, value: 0.0}\n    - {frame: 0, value: 1.0}\n", 4,
     "style.ghost.opacity: keyframe 2: frame 0 is not after frame 0"),
    ("streak:\n  width: 3\nghost: {}\nstreak:\n  opacity: 1\n", 4,
     "'streak' is given twice (also on line 1); keep one"),
    ("streak:\n  width: 3\n  width: 4\n", 3, "'width' is given twice (also on line 2)"),
    ("base: defualt\n", 1, "no style preset named 'defualt' (did you mean 'default'?)"),
    ("base:\nstreak: {width: 2}\n", 1, "base: must name a preset or a .yaml file, got None"),
])
def test_malformed_files_name_file_and_line(tmp_path, text, line, needle):
    path = write(tmp_path, "bad.yaml", text)
    with pytest.raises(StyleError) as info:
        load_style(str(path))
    msg = str(info.value)
    assert msg.startswith(f"{path}:{line}: "), msg
    assert needle in msg
    assert "\n" not in msg
    assert info.value.file == str(path) and info.value.line == line


def test_empty_file_is_an_empty_style(tmp_path):
    assert load_style(str(write(tmp_path, "empty.yaml", "# nothing\n"))) == {}
    assert load_style(str(write(tmp_path, "sec.yaml", "ghost:\n"))) == {"ghost": {}}


def test_style_error_pickles_with_its_location(tmp_path):
    import pickle

    path = write(tmp_path, "bad.yaml", "streak:\n  width: [{frame: x, value: 1}]\n")
    with pytest.raises(StyleError) as info:
        load_style(str(path))
    again = pickle.loads(pickle.dumps(info.value))
    assert str(again) == str(info.value) and again.path == "streak.width" and again.line == 2


def test_set_style_preset_replaces_the_graph_style_then_edits_apply(tmp_path):
    from mcflow import load_graph
    from mcflow.spec import SpecError

    g = write(tmp_path, "g.yaml", "mcflow: 1\nstyle: streaks\nnodes:\n  s: {op: solid, params: {frames: 2}}\n")
    assert load_graph(g).style["ghost"]["enabled"] is False
    blur = load_graph(g, ["style=blur"]).style
    assert blur["ghost"]["interval"] == 0.25 and blur["streak"]["opacity"] == 0.0
    edited = load_graph(g, ["style.ghost.interval=2", "style=blur"]).style
    assert edited["ghost"]["interval"] == 2, "edits apply on top of the chosen preset, in any order"
    with pytest.raises(SpecError, match="style=PRESET"):
        load_graph(g, ["style=[1, 2]"])
    with pytest.raises(SpecError, match="no-such-style"):
        load_graph(g, ["style=no-such-style"])


def test_styles_readme_documents_every_param_and_shows_every_preset(schema):
    folder = data_dir("styles")
    text = (folder / "README.md").read_text(encoding="utf-8")
    for section, params in schema.items():
        for p in params:
            assert f"`{section}.{p}`" in text, f"styles/README.md does not document {section}.{p}"
    for name in preset_names():
        assert f"thumbnails/{name}.png" in text and (folder / "thumbnails" / f"{name}.png").is_file(), name


@pytest.mark.slow
def test_every_preset_renders_the_demo(tmp_path, monkeypatch):
    """Each preset through the whole demo graph (dense ghosting samples fractional frames, where the
    track's LCAT is interpolated): every one runs and draws cues."""
    from mcflow.cli import main

    monkeypatch.delenv("MCFLOW_CACHE", raising=False)
    monkeypatch.chdir(tmp_path)
    small = ["--set", "source.frames=16", "--set", "source.width=160", "--set", "source.height=96"]
    for name in preset_names():
        out = f"demo-{name}.mp4"
        assert main(["run", str(data_dir("graphs") / "demo.yaml"), "-q", *small, "--set", f"style={name}",
                     "-o", out]) == 0, name
        assert (tmp_path / out).stat().st_size > 1000, name
