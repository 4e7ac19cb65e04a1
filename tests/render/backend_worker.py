"""Render the reference disc scene with whatever backend MCFLOW_GL_BACKEND selects.

One process can hold only one GL backend, so the test suite runs this file in a
subprocess per backend and compares the pictures with the in-process ones:

    MCFLOW_GL_BACKEND=osmesa python tests/render/backend_worker.py OUT.npz

It prints one JSON line (backend, renderer) and exits 3 when the backend is
unavailable (the message on stderr). ``--update-golden`` rewrites the golden PNG.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

SCENE_SIZE = (48, 40)  # width, height
GOLDEN = Path(__file__).with_name("golden") / "disc_scene.png"


def scene_discs() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A fixed scene: a fading streak, overlaps, sub-pixel and clipped discs, an invisible one."""
    rng = np.random.default_rng(1234)
    t = np.linspace(0.0, 1.0, 12, dtype=np.float32)
    streak_c = np.stack([4.0 + 36.0 * t, 30.0 - 20.0 * t * (1.0 - t) * 4.0], axis=1)
    streak_r = 1.0 + 5.0 * t  # grows towards the head: older discs smaller
    streak_col = np.stack([np.full_like(t, 0.9), 0.3 + 0.6 * t, 1.0 - t, 0.15 + 0.7 * t], axis=1)
    extra_c = np.array([[-2.0, -1.5], [47.5, 39.0], [24.25, 20.75], [10.0, 8.0], [30.0, 5.0]], np.float32)
    extra_r = np.array([5.0, 7.0, 0.4, 0.0, 3.3], np.float32)
    extra_col = np.array(
        [[0.2, 0.8, 0.1, 0.7], [1.0, 1.0, 1.0, 0.5], [0.0, 0.0, 1.0, 1.0], [1.0, 0.0, 0.0, 1.0], [0.5, 0.5, 0.5, 0.0]],
        np.float32,
    )
    rand_c = rng.uniform([0, 0], SCENE_SIZE, size=(20, 2)).astype(np.float32)
    rand_r = rng.uniform(0.5, 6.0, size=20).astype(np.float32)
    rand_col = rng.uniform(0.0, 1.0, size=(20, 4)).astype(np.float32)
    centers = np.concatenate([streak_c, extra_c, rand_c]).astype(np.float32)
    radii = np.concatenate([streak_r, extra_r, rand_r]).astype(np.float32)
    colors = np.concatenate([streak_col, extra_col, rand_col]).astype(np.float32)
    return centers, radii, colors


def render_scene() -> dict[str, np.ndarray]:
    """Render the scene single-sampled, 4x multisampled, and in two passes (clear=False)."""
    from mcflow.render.discs import DiscRenderer

    centers, radii, colors = scene_discs()
    w, h = SCENE_SIZE
    out = {}
    with DiscRenderer(w, h) as renderer:
        out["plain"] = renderer.render(centers, radii, colors).copy()
        renderer.render(centers[:10], radii[:10], colors[:10])
        out["two_pass"] = renderer.render(centers[10:], radii[10:], colors[10:], clear=False).copy()
    with DiscRenderer(w, h, samples=4) as renderer:
        out["msaa"] = renderer.render(centers, radii, colors).copy()
    return out


def main(argv: list[str]) -> int:
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    from mcflow.render.context import GLUnavailable, describe

    try:
        info = describe()
    except GLUnavailable as exc:
        print(str(exc), file=sys.stderr)
        return 3
    images = render_scene()
    if argv and argv[0] == "--update-golden":
        import cv2

        GOLDEN.parent.mkdir(exist_ok=True)
        cv2.imwrite(str(GOLDEN), cv2.cvtColor(images["plain"], cv2.COLOR_RGBA2BGRA))
        print(f"wrote {GOLDEN}")
        return 0
    np.savez(argv[0], **images)
    print(json.dumps(info))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
