"""Benchmark: 10,000 streak discs on a 1280x720 premultiplied RGBA layer, GL vs OpenCV.

GL: `DiscRenderer.render` (instance upload, draw, readback into a preallocated
array). CPU baseline: per disc, an anti-aliased filled circle (cv2.circle with
LINE_AA and 4 fractional bits) drawn into a small ROI mask, then premultiplied
"over" of that ROI in float32 numpy. Best of a few runs each.

    python bench/discs.py [--discs 10000] [--repeat 5] [--out bench/results/discs.json]
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mcflow.render.context import describe  # noqa: E402
from mcflow.render.discs import DiscRenderer  # noqa: E402

WIDTH, HEIGHT = 1280, 720
SEED = 20240611
SHIFT = 4  # cv2 fractional bits for sub-pixel centres and radii


def make_discs(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(SEED)
    centers = rng.uniform([0.0, 0.0], [WIDTH, HEIGHT], size=(n, 2)).astype(np.float32)
    radii = rng.uniform(2.0, 12.0, size=n).astype(np.float32)
    colors = np.concatenate(
        [rng.uniform(0.0, 1.0, size=(n, 3)), rng.uniform(0.1, 0.8, size=(n, 1))], axis=1
    ).astype(np.float32)
    return centers, radii, colors


def cv2_discs(centers: np.ndarray, radii: np.ndarray, colors: np.ndarray) -> np.ndarray:
    """The CPU baseline: per-disc AA circle mask in an ROI, premultiplied over in float32."""
    layer = np.zeros((HEIGHT, WIDTH, 4), np.float32)
    scale = 1 << SHIFT
    for (cx, cy), r, (cr, cg, cb, ca) in zip(centers.tolist(), radii.tolist(), colors.tolist()):
        x0, y0 = max(int(cx - r) - 2, 0), max(int(cy - r) - 2, 0)
        x1, y1 = min(int(cx + r) + 3, WIDTH), min(int(cy + r) + 3, HEIGHT)
        if x0 >= x1 or y0 >= y1:
            continue
        mask = np.zeros((y1 - y0, x1 - x0), np.uint8)
        center = (int(round((cx - x0) * scale)), int(round((cy - y0) * scale)))
        cv2.circle(mask, center, int(round(r * scale)), 255, -1, cv2.LINE_AA, SHIFT)
        a = mask.astype(np.float32)
        a *= ca / 255.0
        a = a[..., None]
        roi = layer[y0:y1, x0:x1]
        roi *= 1.0 - a
        roi += a * np.float32([cr, cg, cb, 1.0])
    return (layer * 255.0 + 0.5).astype(np.uint8)


def best_of(fn, repeat: int) -> tuple[float, list[float], object]:
    times, result = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return min(times), times, result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--discs", type=int, default=10_000)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--cpu-repeat", type=int, default=3)
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "results" / "discs.json")
    args = parser.parse_args(argv)

    centers, radii, colors = make_discs(args.discs)
    t0 = time.perf_counter()
    renderer = DiscRenderer(WIDTH, HEIGHT)
    out = np.empty((HEIGHT, WIDTH, 4), np.uint8)
    renderer.render(centers, radii, colors, out=out)  # warm-up: shader compile, buffer growth
    setup_s = time.perf_counter() - t0
    gl_best, gl_runs, gl_img = best_of(lambda: renderer.render(centers, radii, colors, out=out), args.repeat)
    gl_img = gl_img.copy()
    renderer.release()
    cpu_best, cpu_runs, cpu_img = best_of(lambda: cv2_discs(centers, radii, colors), args.cpu_repeat)

    diff = np.abs(gl_img.astype(np.int16) - cpu_img)
    info = describe()
    result = {
        "benchmark": "discs",
        "discs": args.discs,
        "size": [WIDTH, HEIGHT],
        "radii_px": [2, 12],
        "seed": SEED,
        "gl": {**info, "best_s": gl_best, "runs_s": gl_runs, "setup_and_first_frame_s": setup_s},
        "cv2": {"opencv": cv2.__version__, "best_s": cpu_best, "runs_s": cpu_runs},
        "speedup": cpu_best / gl_best,
        "agreement": {
            "mean_abs_diff_levels": float(diff.mean()),
            "p99_abs_diff_levels": float(np.percentile(diff, 99)),
            "ink_ratio_gl_over_cv2": float(gl_img[..., 3].sum(dtype=np.int64) / max(1, cpu_img[..., 3].sum(dtype=np.int64))),
        },
        "machine": {"python": platform.python_version(), "cpu": platform.processor() or platform.machine()},
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")

    print(f"{args.discs} discs, radii 2-12 px, {WIDTH}x{HEIGHT} RGBA, best of {args.repeat} (GL) / {args.cpu_repeat} (cv2)")
    print(f"{'method':<34}{'best ms':>10}{'discs/s':>14}")
    print(f"{'GL ' + info['backend'] + ' (' + info['renderer'][:18] + ')':<34}{gl_best * 1e3:>10.1f}{args.discs / gl_best:>14,.0f}")
    print(f"{'cv2.circle LINE_AA + numpy over':<34}{cpu_best * 1e3:>10.1f}{args.discs / cpu_best:>14,.0f}")
    print(f"speedup {result['speedup']:.1f}x; mean |GL - cv2| {diff.mean():.2f} levels; wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
