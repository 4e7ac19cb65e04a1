"""Faults, as a user meets them: kill -9 at any moment, Ctrl-C and SIGTERM with worker processes,
two runs at once, `clean` during a run, a damaged cache.  Each leaves nothing behind and a rerun
gives the same bytes."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
DEMO = REPO / "graphs" / "demo.yaml"
SMALL = ["--set", "source.frames=30", "--set", "source.width=192", "--set", "source.height=108"]
ENV = {**os.environ, "PYTHONPATH": str(REPO)}
ENV.pop("MCFLOW_CACHE", None)

pytestmark = pytest.mark.slow


def mcflow(*args: str) -> list[str]:
    return [sys.executable, "-m", "mcflow", *args]


def run(cwd: Path, *args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(mcflow(*args), cwd=cwd, env=ENV, capture_output=True, text=True, timeout=timeout)


def descendants(pid: int) -> set[int]:
    """Every live process below ``pid`` (by walking /proc)."""
    parent = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if fields[0] != "Z":
                parent[int(d.name)] = int(fields[1])
    out, todo = set(), [pid]
    while todo:
        p = todo.pop()
        kids = [c for c, pp in parent.items() if pp == p]
        out.update(kids)
        todo += kids
    return out


def alive(pids) -> set[int]:
    out = set()
    for p in pids:
        try:
            state = Path(f"/proc/{p}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            out.add(p)
    return out


def wait_for(cond, timeout: float, step: float = 0.02) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(step)
    return cond()


@pytest.fixture(scope="module")
def timed_reference(tmp_path_factory) -> tuple[bytes, float]:
    """The demo's bytes from one uninterrupted run, and how long that run took."""
    d = tmp_path_factory.mktemp("reference")
    t0 = time.monotonic()
    done = run(d, "run", str(DEMO), "-q", *SMALL)
    assert done.returncode == 0, done.stderr
    return (d / "demo.mp4").read_bytes(), time.monotonic() - t0


@pytest.fixture()
def reference(timed_reference) -> bytes:
    return timed_reference[0]


def leftovers(d: Path) -> list[str]:
    """Temporary files beside the output or in the cache's tmp/."""
    return sorted([p.name for p in d.glob(".*mcflow-tmp*")] + [p.name for p in (d / ".mcflow" / "tmp").glob("*")])


def test_kill_9_at_random_moments_then_rerun_gives_the_same_bytes(tmp_path, timed_reference):
    reference, took = timed_reference
    rng = random.Random(8)
    for attempt in range(3):
        d = tmp_path / f"a{attempt}"
        d.mkdir()
        for _ in range(2):   # killed twice, at random moments of a whole run, then run to the end
            proc = subprocess.Popen(mcflow("run", str(DEMO), "-q", *SMALL), cwd=d, env=ENV,
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            time.sleep(rng.uniform(0.2, 0.9 * took))
            proc.kill()
            proc.wait()
        done = run(d, "run", str(DEMO), "-q", *SMALL)
        assert done.returncode == 0, done.stderr
        assert (d / "demo.mp4").read_bytes() == reference
        assert leftovers(d) == []


def test_a_damaged_cache_is_repaired_in_one_run(tmp_path, reference):
    assert run(tmp_path, "run", str(DEMO), "-q", *SMALL).returncode == 0
    blobs = sorted((tmp_path / ".mcflow" / "cas").glob("*/*"))
    for p in random.Random(3).sample(blobs, 12):
        raw = bytearray(p.read_bytes())
        raw[len(raw) // 2] ^= 0x5A
        p.write_bytes(bytes(raw))
    (tmp_path / "demo.mp4").unlink()
    done = run(tmp_path, "run", str(DEMO), "-q", *SMALL)
    assert done.returncode == 0, done.stderr
    assert 1 <= done.stderr.count("is corrupt") <= 12, done.stderr
    assert (tmp_path / "demo.mp4").read_bytes() == reference


def test_two_runs_at_once_take_turns(tmp_path, reference):
    procs = [subprocess.Popen(mcflow("run", str(DEMO), "-q", *SMALL), cwd=tmp_path, env=ENV, text=True,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE) for _ in range(2)]
    outs = [p.communicate(timeout=300) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs
    assert any("waiting for another mcflow run" in err for _, err in outs)
    assert (tmp_path / "demo.mp4").read_bytes() == reference


def test_clean_during_a_run_waits_for_it(tmp_path, reference):
    proc = subprocess.Popen(mcflow("run", str(DEMO), "-q", *SMALL), cwd=tmp_path, env=ENV, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    keys = tmp_path / ".mcflow" / "keys"
    assert wait_for(lambda: any(keys.glob("*/*.json")), 60), "the run got going"
    cleaned = run(tmp_path, "clean")
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert cleaned.returncode == 0, cleaned.stderr
    assert "waiting for the mcflow runs using this cache" in cleaned.stderr
    assert (tmp_path / "demo.mp4").read_bytes() == reference
    assert " 0 entries" in run(tmp_path, "cache").stdout


def _default_sigint() -> None:
    # A shell without job control starts background jobs with Ctrl-C ignored, and a Python started
    # so never installs its handler: the run under test gets the default, wherever pytest runs.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start_with_workers(cwd: Path) -> tuple[subprocess.Popen, set[int]]:
    proc = subprocess.Popen(mcflow("run", str(DEMO), "-q", "--executor", "process", "-j", "2", *SMALL),
                            cwd=cwd, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_default_sigint)
    assert wait_for(lambda: len(descendants(proc.pid)) >= 2 or proc.poll() is not None, 120, 0.05)
    assert proc.poll() is None, "the run ended before its workers could be seen"
    time.sleep(0.3)
    return proc, descendants(proc.pid)


@pytest.mark.parametrize("sig,code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_stops_the_run_and_its_workers_within_two_seconds(tmp_path, sig, code):
    proc, kids = _start_with_workers(tmp_path)
    t0 = time.monotonic()
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=10)
    took = time.monotonic() - t0
    assert proc.returncode == code, err
    assert took < 2.0, f"took {took:.2f} s"
    assert wait_for(lambda: not alive(kids), 2.0), f"workers left: {alive(kids)}"
    assert "Traceback" not in err
    assert not list(tmp_path.glob(".*mcflow-tmp*")), "no temporary output left"


def test_kill_9_of_the_run_leaves_no_worker_behind(tmp_path):
    proc, kids = _start_with_workers(tmp_path)
    proc.kill()
    t0 = time.monotonic()
    proc.stdout.read()   # EOF only once no process holds the pipe any more
    assert time.monotonic() - t0 < 5.0
    proc.wait()
    assert wait_for(lambda: not alive(kids), 3.0), f"workers left: {alive(kids)}"
