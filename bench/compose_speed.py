"""Benchmark: the background plate and the cell compositor at 1280x720 (issue 11).

1. **Plate fill**: the ``background`` op on a synthetic ``crossing`` (2 features, panning camera) of
   150, 300 and 600 frames, each in its own process (peak RSS from ``wait4``). The tracks are the
   scene's exact ones (ground truth), so only the fill is timed.
2. **Composite per frame**: cutting the 2 cells out and rebuilding the frame over the plate with a
   cue layer of streaks (``cut_cells`` + ``composite_cells``: premultiplied integer "over" inside each
   cell's box) against the same composite done per pixel in NumPy floats over the whole frame, on
   the same frames in the same run.

    python bench/compose_speed.py [--frames 150,300,600] [--out bench/results/compose_speed.json]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

W, H = 1280, 720


def truth_tracks(scene):
    """The scene's exact tracks as a TrackSet (contours: the frame-0 outlines)."""
    from mcflow.vision.tracks import FeatureTrack, TrackSet

    tr = scene.truth
    feats = {}
    for name in tr.features:
        n = scene.frames
        feats[name] = FeatureTrack(name=name, frame=0, contour_ref=np.asarray(scene.outlines[name], np.float32),
                                   lcat=np.asarray(tr.lcat[name], np.float64), confidence=np.ones(n),
                                   error=np.zeros(n), occluded=np.zeros(n, bool))
    return TrackSet(fps=scene.fps, width=scene.width, height=scene.height,
                    homographies=np.asarray(tr.camera, np.float64), features=feats)


class Frames:
    def __init__(self, scene):
        self.scene = scene
        self.info = {"width": scene.width, "height": scene.height}

    def __len__(self):
        return self.scene.frames

    def get(self, t):
        return self.scene.frame(t)


def fill_once(frames: int) -> dict:
    """One plate fill, in this process (run by the parent in a child)."""
    from mcflow.nodes.background import background
    from mcflow.synth import make_scene

    scene = make_scene("crossing", width=W, height=H, frames=frames, camera="pan", seed=2)
    tracks = truth_tracks(scene)

    class Bar:
        def update(self, n):
            pass

        def close(self):
            pass

    t0 = time.perf_counter()
    plate = background(Frames(scene), tracks, margin=6, reach=60, progress=lambda n: Bar())
    seconds = time.perf_counter() - t0
    kept = sum(p.mask.size for p in plate.patches)
    return {"frames": frames, "seconds": seconds, "per_frame_ms": 1000 * seconds / frames,
            "patch_px_per_frame": kept / frames}


def child(frames: int) -> dict:
    """``fill_once`` in a fresh process, with its peak resident memory."""
    cmd = [sys.executable, __file__, "--child", str(frames)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True)
    _, status, usage = os.wait4(proc.pid, 0)
    out = json.loads(proc.stdout.read())
    if status != 0:
        raise RuntimeError(f"child for {frames} frames failed")
    out["peak_rss_mb"] = usage.ru_maxrss / 1024
    return out


def _layer(rng, scene, t):
    """A cue layer: a few streak-like premultiplied white strokes behind each feature."""
    import cv2

    layer = np.zeros((H, W, 4), np.uint8)
    for name in scene.truth.features:
        cx, cy = scene.truth.center[name][t]
        for k in range(8):
            y = int(cy + (k - 4) * 6)
            cv2.line(layer, (int(cx - 40), y), (int(cx - 200), y), (220, 220, 220, 220), 3, cv2.LINE_AA)
    return layer


def numpy_per_pixel(plate, cells, layer, frame):
    """The same composite, per pixel over the whole frame in floats (the baseline)."""
    out = plate.astype(np.float32) / 255.0
    for c in cells:
        full = np.zeros((H, W, 4), np.float32)
        full[c.box] = c.rgba.astype(np.float32) / 255.0
        out = full[..., :3] + out * (1.0 - full[..., 3:4])
    lay = layer.astype(np.float32) / 255.0
    out = lay[..., :3] + out * (1.0 - lay[..., 3:4])
    src = frame.astype(np.float32) / 255.0
    for c in cells:
        m = np.zeros((H, W), bool)
        m[c.box] = c.front
        out[m] = src[m]
    return np.clip(out * 255.0 + 0.5, 0, 255).astype(np.uint8)


def composite_speed(n: int = 30) -> dict:
    from mcflow.render.cells import composite_cells, cut_cells
    from mcflow.synth import make_scene

    scene = make_scene("crossing", width=W, height=H, frames=n, camera="pan", seed=2)
    tracks = truth_tracks(scene)
    rng = np.random.default_rng(0)
    data = [(scene.frame(t), scene.plate(t), _layer(rng, scene, t)) for t in range(n)]
    ours, base, diffs = [], [], []
    for t, (frame, plate, layer) in enumerate(data):
        t0 = time.perf_counter()
        cells = cut_cells(frame, tracks, t, margin=6)
        out = composite_cells(plate, cells, layer, frame)
        t1 = time.perf_counter()
        ref = numpy_per_pixel(plate, cells, layer, frame)
        t2 = time.perf_counter()
        ours.append(t1 - t0)
        base.append(t2 - t1)
        diffs.append(int(np.abs(out.astype(int) - ref.astype(int)).max()))
    return {"frames": n, "cells_ms_median": 1000 * float(np.median(ours)), "cells_ms_max": 1000 * float(np.max(ours)),
            "numpy_per_pixel_ms_median": 1000 * float(np.median(base)),
            "speedup": float(np.median(base) / np.median(ours)), "max_level_difference": max(diffs)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", default="150,300,600")
    ap.add_argument("--out", default="bench/results/compose_speed.json")
    ap.add_argument("--child", type=int, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child is not None:
        print(json.dumps(fill_once(args.child)))
        return 0
    fills = [child(int(n)) for n in args.frames.split(",")]
    print(f"plate fill, crossing {W}x{H}, 2 features, panning camera")
    print(f"{'frames':>7} {'seconds':>8} {'ms/frame':>9} {'peak RSS MB':>12} {'hole px/frame':>14}")
    for f in fills:
        print(f"{f['frames']:>7} {f['seconds']:>8.1f} {f['per_frame_ms']:>9.1f} {f['peak_rss_mb']:>12.0f} "
              f"{f['patch_px_per_frame']:>14.0f}")
    comp = composite_speed()
    print(f"\ncomposite per frame at {W}x{H}, 2 cells + cue layer ({comp['frames']} frames)")
    print(f"  cells (box-limited integer over): median {comp['cells_ms_median']:.1f} ms, max {comp['cells_ms_max']:.1f} ms")
    print(f"  NumPy per pixel, floats:          median {comp['numpy_per_pixel_ms_median']:.1f} ms "
          f"({comp['speedup']:.1f}x slower); outputs differ by at most {comp['max_level_difference']} level(s)")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"fill": fills, "composite": comp}, indent=1) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
