"""The bad-media corpus (tests/io/badmedia.py) through the real CLI, in-process: read_video -> write_video.

A bad input is exit code 2 and exactly one line on stderr, ``mcflow: error: ...`` with the key
words, no traceback, in well under 10 s. An awkward input that can be used is used, with the
warning that says what happened to it. stderr is captured at the file-descriptor level (capfd),
so a message printed by FFmpeg or OpenCV themselves would count as an extra line.
"""
from __future__ import annotations

import os
import time

import av
import pytest
import yaml

from mcflow.cli import main
from tests.io import badmedia

LIMIT_S = 10.0


def _graph(workdir, src, params=None, out="out.mp4"):
    g = workdir / "g.yaml"
    source = {"op": "read_video", "params": {"path": str(src), **(params or {})}}
    write = {"op": "write_video", "inputs": {"frames": "source"}, "params": {"path": out}}
    g.write_text(yaml.safe_dump({"mcflow": 1, "nodes": {"source": source, "write": write}}, sort_keys=False))
    return g


def _run(workdir, src, capfd, params=None):
    g = _graph(workdir, src, params)
    t0 = time.perf_counter()
    rc = main(["run", str(g), "-q"])
    seconds = time.perf_counter() - t0
    out, err = capfd.readouterr()
    return rc, out, err, seconds


@pytest.mark.parametrize("case", sorted(badmedia.ERRORS))
def test_bad_input_is_one_clear_error(case, workdir, capfd):
    make, words = badmedia.ERRORS[case]
    src = make(workdir)
    rc, out, err, seconds = _run(workdir, src, capfd)
    lines = err.splitlines()
    assert rc == 2, (rc, err)
    assert len(lines) == 1 and lines[0].startswith("mcflow: error: "), err
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert "Traceback" not in out + err and "internal error" not in err
    assert seconds < LIMIT_S, f"{case} took {seconds:.1f} s"
    assert not (workdir / "out.mp4").exists()
    assert [p.name for p in workdir.iterdir() if ".mcflow-tmp-" in p.name] == []   # no temporary left


@pytest.mark.parametrize("case", sorted(badmedia.WARNINGS))
def test_usable_input_is_used_with_a_warning(case, workdir, capfd):
    make, params, frames, size, words = badmedia.WARNINGS[case]
    src = make(workdir)
    rc, out, err, seconds = _run(workdir, src, capfd, params)
    assert rc == 0, err
    warnings = [line for line in err.splitlines() if line.startswith("mcflow: warning: ")]
    assert len(warnings) == 1, err   # said once, by the node that read the clip
    for w in words:
        assert w in warnings[0], (w, warnings[0])
    assert "error" not in err and "Traceback" not in err
    assert seconds < LIMIT_S
    with av.open(str(workdir / "out.mp4")) as c:
        decoded = list(c.decode(video=0))
    if frames is not None:
        assert len(decoded) == frames
    assert (decoded[0].width, decoded[0].height) == size
    # A rerun is all cached and says the warning again (the engine keeps it with the result).
    rc, out, err, _ = _run(workdir, src, capfd, params)
    assert rc == 0 and words[0] in err


@pytest.mark.parametrize("case", sorted(badmedia.VALID))
def test_awkward_but_valid_input_is_quiet(case, workdir, capfd):
    make, params, frames, size = badmedia.VALID[case]
    src = make(workdir)
    rc, out, err, _ = _run(workdir, src, capfd, params)
    assert rc == 0, err
    assert "mcflow: warning" not in err and "error" not in err
    with av.open(str(workdir / "out.mp4")) as c:
        decoded = list(c.decode(video=0))
    assert len(decoded) == frames and (decoded[0].width, decoded[0].height) == size


# Not regular files: refused by the engine before any op reads them (issue #8, engine side).
@pytest.mark.parametrize("kind", ["dev_zero", "fifo"])
def test_engine_refuses_devices_and_fifos(kind, workdir, capfd):
    if kind == "dev_zero":
        src = "/dev/zero"
    else:
        src = workdir / "pipe.mp4"
        os.mkfifo(src)
    rc, out, err, seconds = _run(workdir, src, capfd)
    lines = err.splitlines()
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("mcflow: error: "), err
    assert "not a file" in lines[0] or "regular file" in lines[0], lines[0]
    assert seconds < LIMIT_S
