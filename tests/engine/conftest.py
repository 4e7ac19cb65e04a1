"""Test ops written to temporary modules (one op per module, as in mcflow.nodes),
so tests can edit an op's code and see exactly that op recompute."""

from __future__ import annotations

import importlib
import sys
import textwrap
from types import SimpleNamespace

import pytest

HEAD = "from mcflow.op import Frame, Style, node\nfrom mcflow_test_log import LOG\n\n"

OPS = {
    "t_num": '''
@node("t_num")
def t_num(*, value: int = 1) -> dict:
    LOG.append("t_num")
    return {"value": value}
''',
    "t_tens": '''
@node("t_tens")
def t_tens(num) -> dict:
    LOG.append("t_tens")
    return {"tens": num["value"] // 10}
''',
    "t_sum": '''
@node("t_sum")
def t_sum(a, b=None, *, offset: int = 0) -> dict:
    LOG.append("t_sum")
    return {"sum": a["tens"] + (b["value"] if b else 0) + offset}
''',
    "t_paint": '''
@node("t_paint", per_frame=True, style={"streak": {}})
def t_paint(t, frames: Frame, *, level: float = 1.0, style: Style) -> object:
    import numpy as np

    LOG.append(("t_paint", t))
    out = frames.copy()
    out[..., 0] = np.uint8(min(255, level * 10))
    out[..., 1] = np.uint8(min(255, style["streak"]["width"] * 10))
    return out
''',
    "t_copy": '''
@node("t_copy", per_frame=True)
def t_copy(t, frames: Frame) -> object:
    LOG.append(("t_copy", t))
    return frames
''',
    "t_size": '''
from mcflow.op import FrameSize


@node("t_size", per_frame=True)
def t_size(t, frames: FrameSize) -> object:
    import numpy as np

    LOG.append(("t_size", t, frames))
    return np.full((*frames, 3), t, np.uint8)
''',
    "t_warn": '''
@node("t_warn")
def t_warn(*, value: int = 1) -> dict:
    from mcflow.log import warn

    LOG.append("t_warn")
    warn(f"value {value} looks odd")
    return {"value": value}
''',
    "t_parts": '''
from mcflow.op import Checkpoint


@node("t_parts")
def t_parts(*, parts: int = 4, checkpoint: Checkpoint) -> dict:
    done = []
    for i in range(parts):
        got = checkpoint.get(f"part{i}")
        if got is None:
            LOG.append(("t_parts", i))
            got = {"square": i * i}
            checkpoint.put(f"part{i}", got)
        done.append(got["square"])
    return {"squares": done}
''',
    "t_boom": '''
@node("t_boom", per_frame=True)
def t_boom(t, frames: Frame, *, at: int = -1) -> object:
    LOG.append(("t_boom", t))
    if t == at:
        raise ValueError(f"frame {t} is bad")
    return frames
''',
    "t_sink": '''
from mcflow.op import Frames, OutPath


@node("t_sink")
def t_sink(frames: Frames, *, path: OutPath = "sums.json", reads: int = -1, fail_after: int = -1) -> dict:
    import json
    from pathlib import Path

    LOG.append("t_sink")
    sums = []
    for t in range(len(frames) if reads < 0 else reads):
        if t == fail_after:
            raise OSError("the disk is full")
        sums.append(int(frames.get(t).astype("int64").sum()))
        LOG.append(("t_sink", t))
    Path(path).write_text(json.dumps(sums))
    return {"frames": len(sums)}
''',
}


@pytest.fixture()
def ops(tmp_path, monkeypatch):
    """Fresh test ops.  Returns a namespace: LOG, source(op), rewrite(op, new_source)."""
    mod_dir = tmp_path / "opsmod"
    mod_dir.mkdir()
    (mod_dir / "mcflow_test_log.py").write_text("LOG = []\n")
    for name, body in OPS.items():
        (mod_dir / f"mcflow_test_{name}.py").write_text(HEAD + textwrap.dedent(body))
    monkeypatch.syspath_prepend(str(mod_dir))
    names = ["mcflow_test_log"] + [f"mcflow_test_{n}" for n in OPS]
    for n in names:
        sys.modules.pop(n, None)
    importlib.invalidate_caches()
    mods = {n: importlib.import_module(n) for n in names}
    log_mod = mods["mcflow_test_log"]

    def rewrite(op: str, source: str) -> None:
        (mod_dir / f"mcflow_test_{op}.py").write_text(source)
        importlib.invalidate_caches()
        importlib.reload(mods[f"mcflow_test_{op}"])

    def source(op: str) -> str:
        return (mod_dir / f"mcflow_test_{op}.py").read_text()

    yield SimpleNamespace(LOG=log_mod.LOG, rewrite=rewrite, source=source)
    for n in names:
        sys.modules.pop(n, None)
