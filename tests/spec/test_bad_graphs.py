"""A corpus of bad graphs: each gives its own one-line message, exit code 2, quickly.

Stored cases live in ``bad/``: the first line is ``# expect: MESSAGE PART`` (run with ``mcflow
run``) or ``# expect (explain): MESSAGE PART`` (run with ``mcflow explain``). Cases too big or too
odd to store (bombs, deep nesting, a 5 MB file, UTF-16, folders where files belong) are written
into the test's folder by the generators below.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from mcflow.cli import main

BAD = sorted((Path(__file__).parent / "bad").glob("*.yaml"))
SOLID = "nodes:\n  source: {op: solid}\n"


def expected(path: Path) -> tuple[str, str]:
    """(command, message part) from a stored case's first line."""
    first = path.read_text(encoding="utf-8", errors="replace").splitlines()[0]
    for command in ("run", "explain"):
        prefix = "# expect: " if command == "run" else "# expect (explain): "
        if first.startswith(prefix):
            return command, first.removeprefix(prefix)
    raise AssertionError(f"{path.name}: the first line must be '# expect: ...' or '# expect (explain): ...'")


def check(command: str, graph: str, needles: list[str], capsys) -> str:
    start = time.perf_counter()
    code = main([command, graph])
    took = time.perf_counter() - start
    out = capsys.readouterr()
    err = out.err
    assert code == 2, (code, err)
    assert err.startswith("mcflow: error: "), err
    assert len(err.strip().splitlines()) == 1, f"one short line: {err}"
    assert "Traceback" not in err and "internal error" not in err
    for needle in needles:
        assert needle in err, err
    assert took < 10, f"{took:.1f} s"
    return err


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_bad_graph(path, workdir, capsys):
    command, needle = expected(path)
    check(command, str(path), [needle], capsys)


# --------------------------------------------------------------------------- generated cases
def alias_bomb(d: Path) -> str:
    text = 'mcflow: 1\na: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
    for i in range(1, 9):
        prev, cur = chr(96 + i), chr(97 + i)
        text += f"{cur}: &{cur} [{','.join(['*' + prev] * 9)}]\n"
    (d / "bomb.yaml").write_text(text + SOLID, encoding="utf-8")
    assert len(text) < 800
    return "bomb.yaml"


def deep_flow(d: Path) -> str:
    (d / "deep.yaml").write_text("mcflow: 1\ndescription: " + "[" * 5000 + "]" * 5000 + "\n" + SOLID)
    return "deep.yaml"


def deep_block(d: Path) -> str:
    text = "mcflow: 1\n" + SOLID + "".join("  " * i + f"k{i}:\n" for i in range(200))
    (d / "deep.yaml").write_text(text, encoding="utf-8")
    return "deep.yaml"


def deep_aliases(d: Path) -> str:
    text = "mcflow: 1\ndescription: &a0 [x]\n" + "".join(f"a{i}: &a{i} [*a{i - 1}]\n" for i in range(1, 200))
    (d / "deep.yaml").write_text(text + SOLID, encoding="utf-8")
    return "deep.yaml"


def five_mb(d: Path) -> str:
    (d / "big.yaml").write_text("mcflow: 1\n" + SOLID + ("# padding " + "x" * 90 + "\n") * 50_000)
    return "big.yaml"


def many_values(d: Path) -> str:
    (d / "many.yaml").write_text("mcflow: 1\ndescription: [" + ",".join(["1"] * 250_000) + "]\n" + SOLID)
    return "many.yaml"


def utf16(d: Path) -> str:
    (d / "utf16.yaml").write_bytes(("mcflow: 1\n" + SOLID).encode("utf-16"))
    return "utf16.yaml"


def utf16_no_bom(d: Path) -> str:
    (d / "utf16.yaml").write_bytes(("mcflow: 1\n" + SOLID).encode("utf-16-le"))
    return "utf16.yaml"


def nul_byte(d: Path) -> str:
    (d / "nul.yaml").write_bytes(b"mcflow: 1\n" + SOLID.encode() + b"description: a\x00b\n")
    return "nul.yaml"


def latin1(d: Path) -> str:
    (d / "latin1.yaml").write_bytes(b"mcflow: 1\ndescription: caf\xe9\n" + SOLID.encode())
    return "latin1.yaml"


def control_char(d: Path) -> str:
    (d / "bell.yaml").write_text("mcflow: 1\ndescription: ding\x07\n" + SOLID, encoding="utf-8")
    return "bell.yaml"


def bom_then_bad(d: Path) -> str:   # a UTF-8 BOM is fine: the error is the graph's own
    (d / "bom.yaml").write_bytes(b"\xef\xbb\xbfmcflow: 2\n" + SOLID.encode())
    return "bom.yaml"


def graph_is_folder(d: Path) -> str:
    (d / "graph.yaml").mkdir()
    return "graph.yaml"


def graph_missing(d: Path) -> str:
    return "no_such_graph.yaml"


def style_is_folder(d: Path) -> str:
    (d / "mine.yaml").mkdir()
    (d / "g.yaml").write_text("mcflow: 1\nstyle: mine.yaml\n" + SOLID, encoding="utf-8")
    return "g.yaml"


def bad_style_file(d: Path) -> str:
    (d / "mine.yaml").write_text("base: ghosts\nghost:\n  interval: 0\n", encoding="utf-8")
    (d / "g.yaml").write_text("mcflow: 1\nstyle: mine.yaml\n" + SOLID, encoding="utf-8")
    return "g.yaml"


def outlines_are_folder(d: Path) -> str:
    (d / "outlines.json").mkdir()
    (d / "g.yaml").write_text(
        "mcflow: 1\nnodes:\n  source: {op: synthetic, params: {frames: 3, width: 64, height: 48}}\n"
        "  camera: {op: camera, inputs: {frames: source}}\n"
        "  track: {op: track, inputs: {frames: source, camera: camera}, params: {outlines: outlines.json}}\n",
        encoding="utf-8")
    return "g.yaml"


def video_is_folder_of_nothing(d: Path) -> str:
    (d / "clip.mp4").mkdir()
    (d / "g.yaml").write_text("mcflow: 1\nnodes:\n  source: {op: read_video, params: {path: clip.mp4}}\n",
                              encoding="utf-8")
    return "g.yaml"


def too_many_nodes(d: Path) -> str:
    nodes = "".join(f"  n{i}: {{op: solid}}\n" for i in range(1001))
    (d / "g.yaml").write_text("mcflow: 1\nnodes:\n" + nodes, encoding="utf-8")
    return "g.yaml"


def fifo(d: Path) -> str:
    if not hasattr(os, "mkfifo"):
        pytest.skip("no FIFOs here")
    os.mkfifo(d / "pipe.yaml")
    return "pipe.yaml"


GENERATED = [
    (alias_bomb, "run", ["bomb.yaml:", "expands to more than 200000 values", "alias '*"]),
    (alias_bomb, "explain", ["expands to more than 200000 values"]),
    (deep_flow, "explain", ["deep.yaml:2:", "nest more than 32 levels deep"]),
    (deep_block, "run", ["deep.yaml:36:", "nest more than 32 levels deep"]),
    (deep_aliases, "explain", ["nests lists and mappings more than 32 levels deep"]),
    (five_mb, "explain", ["big.yaml:", "MB; mcflow reads at most 1.0 MB of YAML"]),
    (many_values, "run", ["holds more than 200000 values"]),
    (utf16, "run", ["utf16.yaml:", "UTF-16 or UTF-32 text; save it as UTF-8"]),
    (utf16_no_bom, "explain", ["looks like UTF-16 text; save it as UTF-8"]),
    (nul_byte, "run", ["nul.yaml:4:", "holds a NUL byte"]),
    (latin1, "explain", ["latin1.yaml:2:", "not UTF-8 text (byte 0xe9)"]),
    (control_char, "run", ["bell.yaml:2:", "control character U+0007"]),
    (bom_then_bad, "explain", ["bom.yaml:1: unsupported graph version 2"]),
    (graph_is_folder, "run", ["graph.yaml:", "the graph file is a folder"]),
    (graph_missing, "explain", ["no_such_graph.yaml:", "graph file not found"]),
    (style_is_folder, "run", ["g.yaml:2:", "is a folder"]),
    (bad_style_file, "explain", ["mine.yaml:3: style.ghost.interval: must be a number in [0.015625, 1000], got 0"]),
    (outlines_are_folder, "run", ["node 'track'", "is a folder"]),
    (video_is_folder_of_nothing, "run", ["node 'source'", "clip.mp4"]),
    (too_many_nodes, "explain", ["the graph has 1001 nodes; mcflow runs at most 1000"]),
    (fifo, "run", ["pipe.yaml:", "not a regular file"]),
]


@pytest.mark.parametrize("make,command,needles", GENERATED,
                         ids=[f"{m.__name__}-{c}" for m, c, _ in GENERATED])
def test_generated_bad_graph(make, command, needles, workdir, capsys):
    check(command, make(workdir), needles, capsys)


def test_corpus_is_large_enough():
    assert len(BAD) + len(GENERATED) >= 60
    assert {expected(p)[0] for p in BAD} == {"run", "explain"}


@pytest.mark.parametrize("item,message", [
    ("render.opacty=0.5", "op 'render' has no param 'opacty' (did you mean 'opacity'?)"),
    ("rendr.opacity=0.5", "no node 'rendr' (did you mean 'render'?)"),
    ("render.opacity", "expected NAME.PARAM=VALUE"),
    ("style.streak.widht=3", "did you mean 'width'"),
    ("render.opacity=high", "param 'opacity' must be float in [0, 1], got 'high'"),
    ("render.opacity=1.5", "param 'opacity' must be float in [0, 1], got 1.5"),
    ("render.opacity=.nan", "NaN and infinity are not accepted"),
    ("source.frames=1e12", "--set source.frames=1e12: node 'source': param 'frames' must be int in [1, 100000]"),
    ("style.echo.count=1e8", "--set style.echo.count=1e8: style.echo.count: must be an integer in [0, 64]"),
    ("style.streak.secondary=1000000", "must be an integer in [0, 16], got 1000000"),
    ("render.opacity=!!python/name:os.system", "unsupported YAML tag '!!python/name:os.system'"),
    ("source.seed=" + "[" * 100 + "]" * 100, "nest more than 32 levels deep"),
    ("style.ghost.interval=0.001", "must be a number in [0.015625, 1000]"),
    ("style.ghost.interval=0.02", "ghosting would draw 900 lines per streak"),
])
def test_bad_overrides(item, message, workdir, capsys):
    demo = Path(__file__).resolve().parents[2] / "graphs" / "demo.yaml"
    # (on the ghosts preset: the demo's own draws no ghosting lines to count)
    assert main(["explain", str(demo), "--set", "style=ghosts", "--set", item]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1, err


def test_debug_shows_the_traceback(workdir):
    from mcflow.spec import SpecError

    with pytest.raises(SpecError):
        main(["--debug", "run", str(BAD[0])])
