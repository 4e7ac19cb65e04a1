"""Benchmark: the background plate and the cell compositor at 1280x720 (issue 11).

1. **Plate fill**: the ``background`` op (two sweeps over the clip, a mosaic each) on a synthetic
   ``crossing`` (2 features, panning camera) of 150 frames, played back and forth to 150, 300 and 600
   frames so the features move as fast at every length; each length in its own process (peak RSS
   from ``wait4``), its patches streamed into a store in a temporary folder. The frames are rendered
   once into a raw file and read from it (a decoder's cost, not the scene's); the tracks are the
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


BASE = 150   # frames of the scene, played back and forth


def pingpong(k: int) -> int:
    """Frame ``k`` of the back-and-forth playback -> the scene's frame."""
    k %= 2 * BASE - 2
    return k if k < BASE else 2 * BASE - 2 - k


def scene():
    from mcflow.synth import make_scene

    return make_scene("crossing", width=W, height=H, frames=BASE, camera="pan", seed=2)


def truth_tracks(scene, order=None):
    """The scene's exact tracks as a TrackSet (contours: the frame-0 outlines), its frames in ``order``."""
    from mcflow.vision.tracks import FeatureTrack, TrackSet

    tr = scene.truth
    order = np.arange(scene.frames) if order is None else np.asarray(order)
    n = len(order)
    feats = {}
    for name in tr.features:
        feats[name] = FeatureTrack(name=name, frame=0, contour_ref=np.asarray(scene.outlines[name], np.float32),
                                   lcat=np.asarray(tr.lcat[name], np.float64)[order], confidence=np.ones(n),
                                   error=np.zeros(n), occluded=np.zeros(n, bool))
    return TrackSet(fps=scene.fps, width=scene.width, height=scene.height,
                    homographies=np.asarray(tr.camera, np.float64)[order], features=feats)


class RawFrames:
    """The back-and-forth clip, read frame by frame from a raw file of the scene's frames."""

    def __init__(self, path: str, frames: int):
        self.path, self.n = path, frames
        self.info = {"width": W, "height": H}

    def __len__(self):
        return self.n

    def get(self, k):
        return np.fromfile(self.path, np.uint8, count=H * W * 3, offset=pingpong(k) * H * W * 3).reshape(H, W, 3)


def render_raw(path: str) -> None:
    sc = scene()
    with open(path, "wb") as f:
        for t in range(BASE):
            f.write(np.ascontiguousarray(sc.frame(t)).tobytes())


def fill_once(frames: int, raw: str) -> dict:
    """One plate fill, in this process (run by the parent in a child)."""
    import tempfile

    from mcflow.engine.store import Store
    from mcflow.engine.worker import Checkpoints
    from mcflow.nodes.background import background

    tracks = truth_tracks(scene(), [pingpong(k) for k in range(frames)])

    class Bar:
        def update(self, n):
            pass

        def close(self):
            pass

    with tempfile.TemporaryDirectory() as tmp:
        store = Store(Path(tmp) / "cache")
        t0 = time.perf_counter()
        plate = background(RawFrames(raw, frames), tracks, margin=6, reach=60, progress=lambda n: Bar(),
                           checkpoint=Checkpoints(store, "bench"))
        seconds = time.perf_counter() - t0
        stored = sum(plate.sizes)
    return {"frames": frames, "seconds": seconds, "per_frame_ms": 1000 * seconds / frames,
            "stored_kb_per_frame": stored / 1024 / frames}


def child(frames: int, raw: str) -> dict:
    """``fill_once`` in a fresh process, with its peak resident memory."""
    cmd = [sys.executable, __file__, "--child", str(frames), "--raw", raw]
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
    ap.add_argument("--raw", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child is not None:
        print(json.dumps(fill_once(args.child, args.raw)))
        return 0
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        raw = str(Path(tmp) / "frames.raw")
        render_raw(raw)
        fills = [child(int(n), raw) for n in args.frames.split(",")]
    print(f"plate fill, crossing {W}x{H}, 2 features, panning camera, {BASE} frames played back and forth")
    print(f"{'frames':>7} {'seconds':>8} {'ms/frame':>9} {'peak RSS MB':>12} {'stored KB/frame':>16}")
    for f in fills:
        print(f"{f['frames']:>7} {f['seconds']:>8.1f} {f['per_frame_ms']:>9.1f} {f['peak_rss_mb']:>12.0f} "
              f"{f['stored_kb_per_frame']:>16.1f}")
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
