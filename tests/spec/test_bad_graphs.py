"""A corpus of bad graphs: each gives its own one-line message and exit code 2."""

from __future__ import annotations

from pathlib import Path

import pytest

from mcflow.cli import main

BAD = sorted((Path(__file__).parent / "bad").glob("*.yaml"))


def expected(path: Path) -> str:
    first = path.read_text().splitlines()[0]
    assert first.startswith("# expect: ")
    return first.removeprefix("# expect: ")


def test_corpus_is_large_enough():
    assert len(BAD) >= 15


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_bad_graph(path, workdir, capsys):
    code = main(["run", str(path)])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("mcflow: error: ")
    assert expected(path) in err, err
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, "one short message"


@pytest.mark.parametrize("item,message", [
    ("render.opacty=0.5", "op 'render' has no param 'opacty' (did you mean 'opacity'?)"),
    ("rendr.opacity=0.5", "no node 'rendr' (did you mean 'render'?)"),
    ("render.opacity", "expected NAME.PARAM=VALUE"),
    ("style.streak.widht=3", "did you mean 'width'"),
    ("render.opacity=high", "param 'opacity' must be float in [0, 1], got 'high'"),
    ("render.opacity=1.5", "param 'opacity' must be float in [0, 1], got 1.5"),
])
def test_bad_overrides(item, message, workdir, capsys):
    demo = Path(__file__).resolve().parents[2] / "graphs" / "demo.yaml"
    assert main(["explain", str(demo), "--set", item]) == 2
    assert message in capsys.readouterr().err


def test_debug_shows_the_traceback(workdir):
    from mcflow.spec import SpecError

    with pytest.raises(SpecError):
        main(["--debug", "run", str(BAD[0])])
