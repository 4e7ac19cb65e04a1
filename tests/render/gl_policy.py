"""What a test does when a GL backend is missing: skip locally, fail in CI (``CI`` set)."""

from __future__ import annotations

import os

import pytest


def gl_missing(reason: str) -> None:
    """Skip (locally) or fail (in CI) a test that needs a GL backend that is not there."""
    if os.environ.get("CI"):
        pytest.fail(f"OpenGL backend unavailable in CI (never skipped there): {reason}")
    pytest.skip(f"OpenGL backend unavailable: {reason}")
