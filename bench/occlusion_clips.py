"""Benchmark: cues behind what stands in front of the feature (issue 11), on every real clip.

Each clip of ``../shared/data`` is run through the streak graph twice in one graph: ``render``
with the ``occlusion`` buffer and ``plain`` without it (everything else shared and cached). The
outline is the GT mask at the first fully visible frame. Per clip the table gives the cue pixels
(a layer pixel with alpha > 0, over all frames), the share of them the buffer hid, and the time of
the ``background`` and ``occlusion`` nodes. Clips with no static occluder in front of the
object should lose few cue pixels; on ``davis_soccerball`` the share of cue pixels on the tree
trunk and the pole (their mask: the ball's amodal disc, interpolated between the frames before and
after each occlusion, minus its visible GT mask grown 3 px) is given with and without the buffer.

    python bench/occlusion_clips.py [--clips a,b] [--out bench/results/occlusion_clips.json] [--cache DIR]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import trackbench as tb  # noqa: E402

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"

NODES = """\
  background: {op: background, inputs: {frames: source, track: track}}
  occlusion:  {op: occlusion, inputs: {frames: source, track: track, background: background}}
  render:     {op: render, inputs: {frames: source, select: select, track: track, depth: depth, occlusion: occlusion}}
  plain:      {op: render, inputs: {frames: source, select: select, track: track, depth: depth}}
"""
# The soccer ball's occlusions (data README: tree ~3-7, pole ~18-23), bracketed by frames where it is
# fully visible: the amodal disc is interpolated between them.
SOCCER_SPANS = ((1, 10), (16, 25))


def soccer_occluders(clip: Path, shape: tuple[int, int]) -> np.ndarray:
    """(H, W) bool: the trunk and the pole where the ball passed behind them (see the module doc)."""
    def disc(t):
        m = cv2.imread(str(clip / "masks" / f"{t:05d}.png"), cv2.IMREAD_UNCHANGED) > 0
        ys, xs = np.nonzero(m)
        return np.array([xs.mean(), ys.mean(), np.sqrt(m.sum() / np.pi)]), m

    out = np.zeros(shape, bool)
    for a, b in SOCCER_SPANS:
        pa, pb = disc(a)[0], disc(b)[0]
        for t in range(a + 1, b):
            x, y, r = pa + (pb - pa) * (t - a) / (b - a)
            d = np.zeros(shape, np.uint8)
            cv2.circle(d, (int(round(x)), int(round(y))), max(int(r - 4), 1), 1, -1)
            seen = cv2.dilate(disc(t)[1].astype(np.uint8), np.ones((7, 7), np.uint8)) > 0
            out |= (d > 0) & ~seen
    return out


def run_clip(clip: Path, cache: str | None = None) -> dict:
    from mcflow import spec
    from mcflow.engine.run import Runner
    from mcflow.engine.store import Store
    from mcflow.nodes import all_ops

    gt = tb.load_clip_gt(clip)
    text, f0 = tb.clip_graph_text(clip, NODES)
    with tempfile.TemporaryDirectory() as tmp:
        g = spec.parse_graph(text, file="occ.yaml", path=Path(tmp) / "occ.yaml", ops=all_ops(),
                             overrides=["style=ghosts"])
        runner = Runner(g, Store(Path(cache) / clip.name if cache else Path(tmp) / "cache"))
        t0 = time.perf_counter()
        report = runner.run(["render", "plain"])
        wall = time.perf_counter() - t0
        seconds = {n: r.get("seconds") for n, r in report.to_json()["nodes"].items()}
        with_buf, without = runner.value("render"), runner.value("plain")
        n = len(with_buf)
        cues = hidden = 0
        occ = soccer_occluders(clip, (gt.height, gt.width)) if clip.name == "davis_soccerball" else None
        on = {"with": 0, "without": 0}
        for t in range(n):
            a, b = with_buf.get(t)[..., 3] > 0, without.get(t)[..., 3] > 0
            cues += int(b.sum())
            hidden += int((b & ~a).sum())
            if occ is not None:
                on["with"] += int((a & occ).sum())
                on["without"] += int((b & occ).sum())
        out = {"clip": clip.name, "frames": n, "outline_frame": f0, "cue_px": cues,
               "hidden_share": hidden / cues if cues else 0.0, "wall_s": wall,
               "background_s": seconds.get("background"), "occlusion_s": seconds.get("occlusion")}
        if occ is not None:
            with_px = cues - hidden
            out["on_occluders_with"] = on["with"] / with_px if with_px else 0.0
            out["on_occluders_without"] = on["without"] / cues if cues else 0.0
        return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--clips", default=None, help="comma-separated clip names (default: every clip)")
    ap.add_argument("--out", default="bench/results/occlusion_clips.json")
    ap.add_argument("--cache", default=None, help="keep each clip's store under this folder (reruns reuse the tracking)")
    args = ap.parse_args()
    names = args.clips.split(",") if args.clips else sorted(p.name for p in DATA.iterdir() if (p / "meta.json").exists())
    rows, results = [], []
    for name in names:
        r = run_clip(DATA / name, args.cache)
        results.append(r)
        rows.append([name, str(r["frames"]), str(r["cue_px"]), tb.fmt(100 * r["hidden_share"]),
                     tb.fmt(100 * r["on_occluders_without"]) if "on_occluders_without" in r else "-",
                     tb.fmt(100 * r["on_occluders_with"]) if "on_occluders_with" in r else "-",
                     tb.fmt(r["background_s"], ".2f"), tb.fmt(r["occlusion_s"], ".2f")])
        print(f"{name}: done", file=sys.stderr)
    print(tb.format_table(["clip", "frames", "cue px", "hidden %", "on occl. % (no buffer)",
                           "on occl. % (buffer)", "background s", "occlusion s"], rows))
    tb.write_json(Path(args.out), {"clips": results})
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
