"""Shared fixtures: a temporary store and a working directory per test."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DATA = REPO.parent / "shared" / "data"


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
