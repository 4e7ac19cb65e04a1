"""GL fixtures: one context per test session, GL errors checked around every test that uses it.

Where no GL backend can be started the tests skip with the reason, except when the
environment variable ``CI`` is set: there a missing backend is a failure.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from mcflow.render.context import GLUnavailable, get_context

from .gl_policy import gl_missing


HERE = Path(__file__).resolve().parent


def pytest_collection_modifyitems(items):
    # The hook sees the whole session's items: mark only ours.
    for item in items:
        if "ctx" in getattr(item, "fixturenames", ()) and HERE in Path(item.path).resolve().parents:
            item.add_marker(pytest.mark.gl)


@pytest.fixture(scope="session")
def gl_context():
    try:
        return get_context()
    except GLUnavailable as exc:
        gl_missing(str(exc))


@pytest.fixture
def ctx(gl_context):
    """The session context, with no GL error pending before the test and none left after it."""
    before = gl_context.error
    assert before == "GL_NO_ERROR", f"GL error pending before the test: {before}"
    yield gl_context
    after = gl_context.error
    assert after == "GL_NO_ERROR", f"test left a GL error: {after}"
