"""Shared fixtures: a temporary store and a working directory per test.

The whole session runs in a scratch working directory, so a relative path in a test can never
land in the checkout, and the session fails if it leaves any new file in the checkout.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import tempfile

import pytest
from hypothesis import configuration, settings

# Hypothesis keeps its files in ./.hypothesis, the checkout: send them to a scratch folder, and
# keep no example database, so runs stay reproducible.
configuration.set_hypothesis_home_dir(tempfile.mkdtemp(prefix="mcflow-hypothesis-"))
settings.register_profile("mcflow", database=None)
settings.load_profile("mcflow")

REPO = Path(__file__).resolve().parents[1]
DATA = REPO.parent / "shared" / "data"


def _untracked() -> set[str] | None:
    """Files in the checkout that git does not track (ignored ones included), or None without git."""
    try:
        out = subprocess.run(["git", "status", "--porcelain", "--ignored", "--untracked-files=all"], cwd=REPO,
                             capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return None
    if out.returncode != 0:
        return None
    return {line[3:] for line in out.stdout.splitlines() if line[:2] in ("??", "!!")
            and "__pycache__" not in line}


def pytest_sessionstart(session):
    session.config._mcflow_untracked = _untracked()


def pytest_sessionfinish(session, exitstatus):
    before = getattr(session.config, "_mcflow_untracked", None)
    after = _untracked()
    if before is None or after is None:
        return
    new = sorted(after - before)
    if new:
        print(f"\nthe tests wrote into the checkout: {', '.join(new[:10])}")
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


@pytest.fixture(autouse=True, scope="session")
def _scratch_cwd(tmp_path_factory):
    """Run the session in a scratch folder: nothing relative lands in the checkout."""
    old = Path.cwd()
    os.chdir(tmp_path_factory.mktemp("cwd"))
    yield
    os.chdir(old)


@pytest.fixture()
def store(tmp_path):
    from mcflow.engine.store import Store

    return Store(tmp_path / "cache")


@pytest.fixture()
def workdir(tmp_path, monkeypatch):
    """Run in a fresh directory with the cache inside it."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("MCFLOW_CACHE", raising=False)
    return tmp_path
