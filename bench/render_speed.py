"""Benchmark: one frame of motion cues (streak discs + ghost lines) at 1280x720, GL vs OpenCV.

GL: `CueLayer` per frame: clear, discs (upload, draw), lines (segment build on the
CPU, upload, draw), readback into a preallocated array. CPU baseline, same cues,
same run: per disc an anti-aliased circle (cv2.circle, LINE_AA, 4 fractional
bits) in a small ROI mask, per polyline cv2.polylines (LINE_AA) into an ROI mask,
each premultiplied "over" in float32 numpy. OpenCV strokes have one integer
thickness and colour per call, so the baseline draws each polyline with its mean
width and mean colour: it does less than the GL path (no per-vertex width or
opacity), which makes the speed-up conservative.

Rows: the demo load or the one given on the command line, and the same load times 10. The demo
load is measured: the demo graph (`graphs/demo.yaml`, ghosts preset) is run through `select` at
1280x720 (cached in a scratch store under bench/results/), and its busiest frame's counts of
streak discs, ghost-line vertices and polylines are the load; the cue positions in the timed
rows are random (same counts). A last line times the whole per-frame work of the `render` op
on the demo's real cues (geometry on the CPU, GL draw, readback, depth masks), mean over its frames.

    python bench/render_speed.py [--discs N --ghost-vertices N --polylines N]
                                 [--repeat 20] [--cpu-repeat 3] [--out bench/results/render_speed.json]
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

from mcflow.render.context import describe
from mcflow.cues.options import CueStyle
from mcflow.render.layer import CueLayer

WIDTH, HEIGHT = 1280, 720
SEED = 20240612
SHIFT = 4  # cv2 fractional bits for sub-pixel geometry
TARGET_MS, TARGET_SPEEDUP = 10.0, 5.0


def make_cues(n_discs: int, n_vertices: int, n_lines: int, seed: int = SEED) -> dict:
    """A cue load like the demo's: discs of radius 2-12 px, ghost lines as fading contour arcs.

    The ``n_vertices`` vertices are split as evenly as possible over ``n_lines`` polylines.
    Each polyline is an arc (radius 20-80 px, 90-180 degrees) with widths 1.5-4 px and
    alpha ramping from 0.1 at its oldest end to 0.8.
    """
    rng = np.random.default_rng(seed)
    centers = rng.uniform([0.0, 0.0], [WIDTH, HEIGHT], size=(n_discs, 2)).astype(np.float32)
    radii = rng.uniform(2.0, 12.0, size=n_discs).astype(np.float32)
    disc_colors = np.concatenate(
        [rng.uniform(0.0, 1.0, size=(n_discs, 3)), rng.uniform(0.1, 0.8, size=(n_discs, 1))], axis=1
    ).astype(np.float32)
    counts = np.full(n_lines, n_vertices // max(n_lines, 1), dtype=np.int64)
    counts[: n_vertices - counts.sum()] += 1
    offsets = np.concatenate([[0], np.cumsum(counts)])
    points, colors, widths = [], [], []
    for m in counts.tolist():
        mid = rng.uniform([80.0, 80.0], [WIDTH - 80.0, HEIGHT - 80.0])
        r = rng.uniform(20.0, 80.0)
        start, span = rng.uniform(0.0, 2 * np.pi), rng.uniform(np.pi / 2, np.pi)
        angle = start + np.linspace(0.0, span, m)
        points.append(mid + r * np.stack([np.cos(angle), np.sin(angle)], axis=1))
        rgb = np.tile(rng.uniform(0.0, 1.0, size=3), (m, 1))
        colors.append(np.concatenate([rgb, np.linspace(0.1, 0.8, m)[:, None]], axis=1))
        widths.append(rng.uniform(1.5, 4.0, size=m))
    return {
        "discs": (centers, radii, disc_colors),
        "lines": (
            np.concatenate(points).astype(np.float32) if points else np.zeros((0, 2), np.float32),
            np.concatenate(colors).astype(np.float32) if colors else np.zeros((0, 4), np.float32),
            np.concatenate(widths).astype(np.float32) if widths else np.zeros(0, np.float32),
            offsets,
        ),
    }


def _blend_mask(layer: np.ndarray, x0: int, y0: int, mask: np.ndarray, rgba) -> None:
    a = mask.astype(np.float32)
    a *= rgba[3] / 255.0
    a = a[..., None]
    roi = layer[y0 : y0 + mask.shape[0], x0 : x0 + mask.shape[1]]
    roi *= 1.0 - a
    roi += a * np.float32([rgba[0], rgba[1], rgba[2], 1.0])


def cv2_cues(cues: dict) -> np.ndarray:
    """The CPU baseline: AA masks per disc and per polyline in ROIs, premultiplied over in float32."""
    layer = np.zeros((HEIGHT, WIDTH, 4), np.float32)
    scale = 1 << SHIFT
    centers, radii, colors = cues["discs"]
    for (cx, cy), r, rgba in zip(centers.tolist(), radii.tolist(), colors.tolist()):
        x0, y0 = max(int(cx - r) - 2, 0), max(int(cy - r) - 2, 0)
        x1, y1 = min(int(cx + r) + 3, WIDTH), min(int(cy + r) + 3, HEIGHT)
        if x0 >= x1 or y0 >= y1:
            continue
        mask = np.zeros((y1 - y0, x1 - x0), np.uint8)
        center = (round((cx - x0) * scale), round((cy - y0) * scale))
        cv2.circle(mask, center, round(r * scale), 255, -1, cv2.LINE_AA, SHIFT)
        _blend_mask(layer, x0, y0, mask, rgba)
    points, line_colors, widths, offsets = cues["lines"]
    for p in range(len(offsets) - 1):
        pts = points[offsets[p] : offsets[p + 1]]
        if len(pts) == 0:
            continue
        w = float(widths[offsets[p] : offsets[p + 1]].mean())
        rgba = line_colors[offsets[p] : offsets[p + 1]].mean(axis=0).tolist()
        pad = int(w) + 2
        lo = np.maximum(np.floor(pts.min(axis=0)).astype(int) - pad, 0)
        hi = np.minimum(np.ceil(pts.max(axis=0)).astype(int) + pad + 1, [WIDTH, HEIGHT])
        if (lo >= hi).any():
            continue
        mask = np.zeros((hi[1] - lo[1], hi[0] - lo[0]), np.uint8)
        fixed = np.round((pts - lo) * scale).astype(np.int32)
        cv2.polylines(mask, [fixed], False, 255, max(1, round(w)), cv2.LINE_AA, SHIFT)
        _blend_mask(layer, int(lo[0]), int(lo[1]), mask, rgba)
    return (layer * 255.0 + 0.5).astype(np.uint8)


def gl_frame(layer: CueLayer, cues: dict, out: np.ndarray) -> np.ndarray:
    layer.clear()
    layer.discs(*cues["discs"])
    layer.lines(*cues["lines"])
    return layer.read(out)


def timed(fn, repeat: int) -> tuple[list[float], object]:
    times, result = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return times, result


def run_load(layer: CueLayer, n_discs: int, n_vertices: int, n_lines: int, repeat: int, cpu_repeat: int) -> dict:
    cues = make_cues(n_discs, n_vertices, n_lines)
    out = np.empty((HEIGHT, WIDTH, 4), np.uint8)
    gl_frame(layer, cues, out)  # warm-up: buffer growth for this load
    gl_times, gl_img = timed(lambda: gl_frame(layer, cues, out), repeat)
    gl_img = gl_img.copy()
    cpu_times, cpu_img = timed(lambda: cv2_cues(cues), cpu_repeat)
    gl_ms, cpu_ms = 1e3 * float(np.median(gl_times)), 1e3 * float(np.median(cpu_times))
    diff = np.abs(gl_img.astype(np.int16) - cpu_img)
    return {
        "discs": n_discs,
        "ghost_vertices": n_vertices,
        "polylines": n_lines,
        "gl_ms_per_frame": gl_ms,
        "gl_best_ms": 1e3 * min(gl_times),
        "cv2_ms_per_frame": cpu_ms,
        "cv2_best_ms": 1e3 * min(cpu_times),
        "speedup": cpu_ms / gl_ms,
        "agreement": {
            "mean_abs_diff_levels": float(diff.mean()),
            "ink_ratio_gl_over_cv2": float(
                gl_img[..., 3].sum(dtype=np.int64) / max(1, cpu_img[..., 3].sum(dtype=np.int64))
            ),
        },
    }


def demo_cues():
    """The demo's analysis at 1280x720 (select, track, style) from a scratch cache."""
    from mcflow.engine.run import Runner
    from mcflow.engine.store import Store
    from mcflow import load_graph

    graph = load_graph(Path(__file__).resolve().parents[1] / "graphs" / "demo.yaml",
                       [f"source.width={WIDTH}", f"source.height={HEIGHT}"])
    runner = Runner(graph, Store(Path(__file__).resolve().parent / "results" / "render_speed_cache"))
    runner.run(["select"])
    return runner.value("select"), runner.value("track"), graph.style, len(runner.value("source"))


def demo_load(select, track, style, frames) -> dict:
    """Per-frame counts of the demo's cues; the peak frame is the benchmark's demo load."""
    from mcflow.cues.frame import frame_cues
    from mcflow.style import resolve

    counts = []
    for t in range(frames):
        groups = frame_cues(select, track, t, CueStyle.from_style(resolve(style, t)))
        counts.append((sum(len(g.discs[0]) for g in groups), sum(len(p) for g in groups for p in g.lines.points),
                       sum(len(g.lines) for g in groups)))
    c = np.array(counts)
    peak = int(np.argmax(c[:, 0] + c[:, 1]))
    return {"frame": peak, "discs": int(c[peak, 0]), "ghost_vertices": int(c[peak, 1]),
            "polylines": int(max(c[peak, 2], 1)), "mean": c.mean(axis=0).tolist()}


def time_render_op(select, track, style, frames) -> float:
    """Mean ms per frame of the `render` op's work on the demo's cues (geometry + GL + masks)."""
    from mcflow.cues.frame import frame_cues
    from mcflow.render.cues import draw_cues
    from mcflow.style import resolve

    with CueLayer(WIDTH, HEIGHT) as layer:
        draw_cues(layer, frame_cues(select, track, frames // 2, CueStyle.from_style(resolve(style, frames // 2))))  # warm-up
        t0 = time.perf_counter()
        for t in range(frames):
            draw_cues(layer, frame_cues(select, track, t, CueStyle.from_style(resolve(style, t))))
        return 1e3 * (time.perf_counter() - t0) / frames


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--discs", type=int, help="disc count (default: the demo's busiest frame)")
    parser.add_argument("--ghost-vertices", type=int, help="total, over all polylines (default: the demo's)")
    parser.add_argument("--polylines", type=int, help="ghost polylines (default: the demo's)")
    parser.add_argument("--repeat", type=int, default=20, help="GL frames timed per load (median reported)")
    parser.add_argument("--cpu-repeat", type=int, default=3, help="OpenCV frames timed per load")
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "results" / "render_speed.json")
    args = parser.parse_args(argv)
    demo_info = render_op_ms = None
    if None in (args.discs, args.ghost_vertices, args.polylines):
        analysis = demo_cues()
        demo_info = demo_load(*analysis)
        render_op_ms = time_render_op(*analysis)
        args.discs = demo_info["discs"] if args.discs is None else args.discs
        args.ghost_vertices = demo_info["ghost_vertices"] if args.ghost_vertices is None else args.ghost_vertices
        args.polylines = demo_info["polylines"] if args.polylines is None else args.polylines
    if min(args.discs, args.ghost_vertices, args.polylines) < 0 or (args.ghost_vertices and not args.polylines):
        parser.error("loads must be >= 0, and ghost vertices need at least one polyline")

    t0 = time.perf_counter()
    layer = CueLayer(WIDTH, HEIGHT)
    setup_s = time.perf_counter() - t0
    base = (args.discs, args.ghost_vertices, args.polylines)
    rows = [run_load(layer, *[k * v for v in base], args.repeat, args.cpu_repeat) for k in (1, 10)]
    layer.release()

    info = describe()
    demo = rows[0]
    result = {
        "benchmark": "render_speed",
        "size": [WIDTH, HEIGHT],
        "seed": SEED,
        "gl": {**info, "setup_s": setup_s, "repeat": args.repeat},
        "cv2": {"opencv": cv2.__version__, "repeat": args.cpu_repeat},
        "rows": rows,
        "demo_load": demo_info,
        "render_op_ms_per_frame_demo": render_op_ms,
        "targets": {
            "gl_ms_per_frame_max": TARGET_MS,
            "speedup_min": TARGET_SPEEDUP,
            "met": demo["gl_ms_per_frame"] <= TARGET_MS and demo["speedup"] >= TARGET_SPEEDUP,
        },
        "machine": {
            "python": platform.python_version(),
            "cpu": platform.processor() or platform.machine(),
            "cores": len(__import__("os").sched_getaffinity(0)),
        },
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")

    print(f"cue layer {WIDTH}x{HEIGHT}, GL {info['backend']} ({info['renderer']}), median of {args.repeat} (GL) / "
          f"{args.cpu_repeat} (cv2) frames")
    print(f"{'load (discs / ghost vertices / polylines)':<44}{'GL ms':>9}{'OpenCV ms':>11}{'speed-up':>10}")
    for row in rows:
        load = f"{row['discs']:,} / {row['ghost_vertices']:,} / {row['polylines']:,}"
        print(f"{load:<44}{row['gl_ms_per_frame']:>9.2f}{row['cv2_ms_per_frame']:>11.1f}{row['speedup']:>9.1f}x")
    if demo_info:
        print(f"demo load = its busiest frame ({demo_info['frame']}); mean per frame: "
              f"{demo_info['mean'][0]:.0f} discs, {demo_info['mean'][1]:.0f} ghost vertices, "
              f"{demo_info['mean'][2]:.1f} polylines")
        print(f"the render op on the demo's real cues at {WIDTH}x{HEIGHT} (geometry + GL + masks): "
              f"{render_op_ms:.2f} ms per frame (mean over its frames)")
    verdict = "met" if result["targets"]["met"] else "NOT met"
    print(f"targets (demo load: GL <= {TARGET_MS:g} ms, >= {TARGET_SPEEDUP:g}x): {verdict}; wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
