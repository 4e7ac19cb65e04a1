"""Shared helpers for the synthetic-scene tests."""

from __future__ import annotations

import numpy as np
import pytest

from mcflow.synth import make_scene


def _mask_centroid(labels: np.ndarray, label: int) -> np.ndarray:
    """(x, y) mean of the pixel centres carrying ``label`` (OpenCV convention: centre of (i, j) is (j, i))."""
    ys, xs = np.nonzero(labels == label)
    return np.array([xs.mean(), ys.mean()])


@pytest.fixture(scope="session")
def mask_centroid():
    """``mask_centroid(labels, label) -> (x, y)`` of a label image."""
    return _mask_centroid


_CACHE: dict = {}


@pytest.fixture(scope="session")
def scene_of():
    """Memoised ``make_scene`` so that tests share scenes (and their lazily built worlds)."""

    def get(kind: str, **kw):
        key = (kind, tuple(sorted(kw.items())))
        if key not in _CACHE:
            _CACHE[key] = make_scene(kind, **kw)
        return _CACHE[key]

    return get
