"""Locate the data folders shipped with mcflow (``graphs/``, ``shaders/``, ``styles/``).

In a wheel they live inside the package as ``mcflow/_data/<name>``; in a source
checkout (editable install, or running from the repository) they are the
top-level folders of the repository.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

_KINDS = ("graphs", "shaders", "styles")


def data_dir(kind: str) -> Path:
    """Return the folder holding the shipped ``kind`` files (one of graphs, shaders, styles)."""
    if kind not in _KINDS:
        raise ValueError(f"unknown data folder {kind!r}; expected one of {_KINDS}")
    packaged = Path(str(resources.files("mcflow"))) / "_data" / kind
    if packaged.is_dir():
        return packaged
    checkout = Path(__file__).resolve().parent.parent / kind
    if checkout.is_dir():
        return checkout
    raise FileNotFoundError(f"mcflow data folder {kind!r} not found (looked in {packaged} and {checkout})")
