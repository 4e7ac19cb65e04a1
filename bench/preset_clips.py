"""Benchmark: do the style presets give visible cues on real footage (issue 16, item 3)?

Each clip of ``../shared/data`` is tracked once from the GT mask at its first fully visible frame
(camera, track, depth, collisions, trails, sections, select: cached in one store per clip); then
``render`` runs once per preset in ``styles/`` (``--set style=NAME``: only render recomputes). A
frame is *moving* where the feature's camera-compensated centroid moved more than the preset's
``deform.v_min`` px since the frame before; it *has cues* where the cue layer has at least
``--min-px`` pixels with alpha > 0. A preset whose cue is the feature itself (``smear``: its cell
blurred by the cell compositor, nothing in the cue layer) is measured on the composite instead: a
frame has cues where at least ``--min-px`` pixels differ by more than :data:`VISIBLE` levels from
the same composite with no motion to average (``smear.frames=0``: the feature's cell put back as it
is). The table gives,
per clip and preset, the share of moving frames with cues, and per preset its worst clip; the target
is at least 50 % on every clip.

    python bench/preset_clips.py [--clips a,b] [--presets a,b] [--min-px 20] [--cache DIR] [--set NAME=VALUE]
        [--out bench/results/preset_clips.json]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import trackbench as tb  # noqa: E402

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
TARGET = 0.5
VISIBLE = 8   # levels a composited pixel must differ by to count as a visible cue

NODES = """\
  collisions: {op: collisions, inputs: {track: track}}
  render:     {op: render, inputs: {frames: source, select: select, track: track, depth: depth,
                                    collisions: collisions}}
"""
CELLS = NODES + """\
  background: {op: background, inputs: {frames: source, track: track}}
  composite:  {op: composite, inputs: {frames: source, layer: render, background: background, track: track,
                                       depth: depth, collisions: collisions}, params: {mode: cells}}
"""


def moving_frames(track, v_min: float) -> np.ndarray:
    """(T,) bool: frames where the feature (not lost) moved more than ``v_min`` px (compensated)
    since the frame before."""
    ft = next(iter(track.features.values()))
    c = np.array([ft.centroid_at(t) for t in range(len(ft))])
    speed = np.r_[0.0, np.linalg.norm(np.diff(c, axis=0), axis=1)]
    lost = np.asarray(ft.lost, bool)
    return (speed > v_min) & ~lost & ~np.r_[True, lost[:-1]]


def run_clip(clip: Path, presets: list[str], min_px: int, cache: str | None, sets: list[str] = ()) -> dict:
    from mcflow import spec
    from mcflow.engine.run import Runner
    from mcflow.engine.store import Store
    from mcflow.nodes import all_ops

    text, f0 = tb.clip_graph_text(clip, NODES)
    cells, _ = tb.clip_graph_text(clip, CELLS)
    out = {"clip": clip.name, "outline_frame": f0, "presets": {}}
    with tempfile.TemporaryDirectory() as tmp:
        store = Store(Path(cache) / clip.name if cache else Path(tmp) / "cache")
        for name in presets:
            g = spec.parse_graph(text, file="clip.yaml", path=Path(tmp) / "clip.yaml", ops=all_ops(),
                                 overrides=[f"style={name}", *sets])
            on_cells = bool(g.style["smear"]["enabled"])   # the cue is the feature itself: look at the composite
            if on_cells:
                g = spec.parse_graph(cells, file="clip.yaml", path=Path(tmp) / "clip.yaml", ops=all_ops(),
                                     overrides=[f"style={name}", *sets])
            runner = Runner(g, store)
            t0 = time.perf_counter()
            runner.run(["composite" if on_cells else "render"])
            secs = time.perf_counter() - t0
            moving = moving_frames(runner.value("track"), float(g.style["deform"]["v_min"]))
            if on_cells:
                still = Runner(spec.parse_graph(cells, file="clip.yaml", path=Path(tmp) / "clip.yaml", ops=all_ops(),
                                                overrides=[f"style={name}", *sets, "style.smear.frames=0"]), store)
                still.run(["composite"])
                comp, base = runner.value("composite"), still.value("composite")
                lit = [int((np.abs(comp.get(t).astype(np.int16) - base.get(t)).max(axis=2) > VISIBLE).sum())
                       for t in range(len(comp))]
            else:
                layer = runner.value("render")
                lit = [int((layer.get(t)[..., 3] > 0).sum()) for t in range(len(layer))]
            cued = np.array(lit) >= min_px
            out["frames"], out["sections"] = len(cued), len(runner.value("select").sections)
            n = int(moving.sum())
            out["presets"][name] = {"moving": n, "moving_with_cues": int((moving & cued).sum()),
                                    "share": float((moving & cued).sum() / n) if n else None,
                                    "frames_with_cues": int(cued.sum()), "seconds": secs}
            print(f"{clip.name} {name}: {out['presets'][name]['share']}", file=sys.stderr)
    return out


def main() -> int:
    from mcflow.presets import preset_names

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--clips", default=None, help="comma-separated clip names (default: every clip)")
    ap.add_argument("--presets", default=None, help="comma-separated presets (default: every one in styles/)")
    ap.add_argument("--min-px", type=int, default=20, help="cue pixels a frame needs to count as having cues")
    ap.add_argument("--cache", default=None, help="keep each clip's store under this folder (reruns reuse the tracking)")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="an override after style=PRESET, e.g. style.echo.spacing=0.4 (to try a value)")
    ap.add_argument("--out", default="bench/results/preset_clips.json")
    args = ap.parse_args()
    clips = args.clips.split(",") if args.clips else sorted(p.name for p in DATA.iterdir() if (p / "meta.json").exists())
    presets = args.presets.split(",") if args.presets else preset_names()
    results = [run_clip(DATA / c, presets, args.min_px, args.cache, args.set) for c in clips]
    rows = []
    for r in results:
        rows.append([r["clip"], str(r["frames"]), str(r["sections"])]
                    + [tb.fmt(None if r["presets"][p]["share"] is None else 100 * r["presets"][p]["share"], ".0f")
                       for p in presets])
    worst = {p: min((r["presets"][p]["share"] for r in results if r["presets"][p]["share"] is not None), default=None)
             for p in presets}
    rows.append(["worst clip", "", ""] + [tb.fmt(None if worst[p] is None else 100 * worst[p], ".0f") for p in presets])
    print(f"share of moving frames with cues (%), per clip and preset; a frame has cues with >= {args.min_px} "
          f"cue pixels; target >= {100 * TARGET:.0f} % on every clip")
    print(tb.format_table(["clip", "frames", "sections", *presets], rows))
    short = [p for p in presets if worst[p] is not None and worst[p] < TARGET]
    print("target met by every preset" if not short else
          "target NOT met by: " + ", ".join(f"{p} (worst {100 * worst[p]:.0f} %)" for p in short))
    tb.write_json(Path(args.out), {"min_px": args.min_px, "target": TARGET, "clips": results, "worst": worst})
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
