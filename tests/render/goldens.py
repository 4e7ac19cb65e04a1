"""Golden frames: a rendered image against its PNG in ``tests/render/golden/`` (rewritten when
MCFLOW_UPDATE_GOLDEN is set; a picture of rendered | golden | difference is written on failure)."""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np
import pytest

GOLDEN = Path(__file__).with_name("golden")


def check_golden(img: np.ndarray, name: str, tmp_path: Path, *, level: int, share: float, worst: int) -> None:
    """``img`` (H, W, 3 RGB or 4 RGBA uint8) against ``golden/NAME.png``: at most ``share`` of its
    pixels differ by more than ``level`` levels in some channel, and none by more than ``worst``."""
    path = GOLDEN / f"{name}.png"
    rgba = img.shape[2] == 4
    if os.environ.get("MCFLOW_UPDATE_GOLDEN"):
        cv2.imwrite(str(path), cv2.cvtColor(img, cv2.COLOR_RGBA2BGRA if rgba else cv2.COLOR_RGB2BGR))
    golden = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    assert golden is not None, f"missing {path}; rerun with MCFLOW_UPDATE_GOLDEN=1"
    golden = cv2.cvtColor(golden, cv2.COLOR_BGRA2RGBA if rgba else cv2.COLOR_BGR2RGB)
    assert golden.shape == img.shape, f"{name}: rendered {img.shape}, golden {golden.shape}"
    diff = np.abs(img.astype(np.int16) - golden).max(axis=2)
    bad = diff > level
    if bad.mean() > share or diff.max() > worst:
        out = tmp_path / f"{name}_diff.png"
        shown = (lambda a: a[..., 3]) if rgba else (lambda a: cv2.cvtColor(a, cv2.COLOR_RGB2GRAY))
        cv2.imwrite(str(out), np.concatenate([shown(img), shown(golden), (diff * 8).clip(0, 255).astype(np.uint8)], 0))
        pytest.fail(f"{name}: {bad.sum()} pixels differ from the golden frame by > {level} levels (max "
                    f"{diff.max()}); rendered | golden | diff x8: {out}")
