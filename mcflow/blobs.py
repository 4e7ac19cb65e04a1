"""Where a value's blobs are read from in this process.

A value made of blobs in the store (a per-frame op's frames, a background plate's patches) names
them by digest only, so it and its hash do not depend on where the cache lives; whoever runs the
graph makes its store the *active* one here, and the values read through :func:`read_blob`.
"""

from __future__ import annotations

_ACTIVE: list = []


def set_active_store(store) -> None:
    """Make ``store`` the one blobs are read from in this process."""
    _ACTIVE[:] = [store]


def active_store():
    if not _ACTIVE:
        raise RuntimeError("no active mcflow store in this process")
    return _ACTIVE[0]


def read_blob(digest: str) -> bytes:
    """The blob ``digest`` of the active store, verified (the store raises if it is damaged)."""
    return active_store().get_blob(digest)
