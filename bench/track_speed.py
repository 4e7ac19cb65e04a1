"""Benchmark: camera + track + depth speed and peak memory on a 640x360 synthetic clip, next to CSRT.

The 4-feature workload is one ``crossing`` scene (camera panzoom, lighting 0.3, noise 2, H.264)
with its two moving features (ball, box) plus two outlined patches of the textured background
(static in the world, moving in the image with the camera): ``make_scene`` has no 4-object
scene, and a tracked feature costs the same whether it moves or not. CSRT runs on the same four
features in the same process right after mcflow (frames decoded again; its init/update time is
given too).

Each run is a fresh subprocess that reads the clip from its video file (streamed) and reports
its peak RSS (``resource.getrusage``); the 120-frame run is repeated at 480 frames to show that
peak memory does not grow with clip length.

    python bench/track_speed.py [--quick] [--out bench/results/track_speed.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import trackbench as tb  # noqa: E402

TARGET_S = 8.0
SIZE = (640, 360)


def rss_mib(current: bool = False) -> float:
    """Peak (or, with ``current``, present) resident set size of this process, MiB."""
    if current:
        try:
            for line in Path("/proc/self/status").read_text().splitlines():
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
        except OSError:
            pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # KiB on Linux


def child(video: Path, outlines_json: Path) -> dict:
    """One measured run (in its own process): mcflow on the clip, then CSRT on the same features."""
    import cv2

    from mcflow.io import open_frames

    outlines = {k: np.asarray(v, np.float32) for k, v in json.loads(outlines_json.read_text()).items()}
    reader = open_frames(video)
    frames = tb.Frames(reader)
    frames.get(0)
    out = {"frames": len(frames), "features": len(outlines), "rss_start_mib": rss_mib(current=True),
           "peak_rss_start_mib": rss_mib()}
    mc = tb.run_mcflow(frames, outlines, 0, depth=True, contours=False)
    out["mcflow"] = {"error": mc.error, "notes": [n.strip().splitlines()[-1] for n in mc.notes],
                     "seconds": mc.seconds, "depth": mc.depth}
    out["rss_after_mcflow_mib"] = rss_mib()
    t0 = time.perf_counter()
    boxes = {k: tb.polygon_box(p, *SIZE) for k, p in outlines.items()}
    csrt = tb.run_csrt(frames, boxes, 0, backward=False)
    out["csrt"] = {"seconds_total": time.perf_counter() - t0,
                   "seconds_update": sum(c.seconds for c in csrt.values()),
                   "fps_per_object": len(frames) / max(1e-9, np.mean([c.seconds for c in csrt.values()])),
                   "opencv": cv2.__version__}
    out["rss_end_mib"] = rss_mib()
    reader.close()
    return out


def spawn(video: Path, outlines: Path) -> dict:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", str(video), str(outlines)]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        return {"error": f"child exited {proc.returncode}: {proc.stderr.strip().splitlines()[-1:]}"}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def make_clip(tmp: Path, seed: int, frames: int) -> tuple[Path, Path]:
    from mcflow.synth import make_scene

    scene = make_scene("crossing", width=SIZE[0], height=SIZE[1], frames=frames, fps=30.0, seed=seed,
                       camera="panzoom", lighting=0.3, noise=2.0)
    video = tb.encode_scene(scene, tmp / f"crossing_s{seed}_{frames}.mp4")
    outl = tmp / f"crossing_s{seed}_outlines.json"
    feats = {k: np.asarray(v).tolist() for k, v in scene.outlines.items()}
    for name, (x0, y0) in (("patch_top", (280, 24)), ("patch_bottom", (280, 292))):
        feats[name] = [[x0, y0], [x0 + 80, y0], [x0 + 80, y0 + 44], [x0, y0 + 44]]
    outl.write_text(json.dumps(feats))
    return video, outl


def fmt_run(label: str, r: dict) -> list[str]:
    if "error" in r:
        return [label, r["error"]] + [""] * 6
    mc, cs = r["mcflow"], r["csrt"]
    s = mc["seconds"] or {}
    cells = ([tb.fmt(s.get(k), ".2f") for k in ("camera", "track+depth", "total")] if not mc["error"]
             else ["n/a"] * 3)
    return [label, str(r["frames"]), *cells, tb.fmt(cs["seconds_total"], ".2f"),
            tb.fmt(r["rss_after_mcflow_mib"], ".0f"), tb.fmt(r["rss_after_mcflow_mib"] - r["rss_start_mib"], ".0f")]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one scene; memory at 120 vs 240 frames")
    parser.add_argument("--out", type=Path, default=tb.RESULTS / "track_speed.json")
    parser.add_argument("--child", nargs=2, type=Path, metavar=("VIDEO", "OUTLINES"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        print(json.dumps(tb.jsonable(child(*args.child))))
        return 0
    missing = tb.mcflow_missing()
    if missing:
        print(f"mcflow: not available ({missing}); only CSRT runs")
    load0 = os.getloadavg()
    seeds = [0]
    long_n = 240 if args.quick else 480
    runs, t_all = {}, time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for seed in seeds:
            runs[f"crossing_s{seed}_120"] = spawn(*make_clip(tmp, seed, 120))
        runs[f"crossing_s0_{long_n}"] = spawn(*make_clip(tmp, 0, long_n))
    short = [runs[f"crossing_s{s}_120"] for s in seeds]
    ok = all("error" not in r and not r["mcflow"]["error"] for r in short)
    total = sum(r["mcflow"]["seconds"]["total"] for r in short) if ok else None
    csrt_total = sum(r["csrt"]["seconds_total"] for r in short if "error" not in r)
    feats = sum(r.get("features", 0) for r in short)
    r120, rlong = runs["crossing_s0_120"], runs[f"crossing_s0_{long_n}"]
    mem = None
    if "error" not in r120 and "error" not in rlong:
        mem = {"peak_rss_120_mib": r120["rss_after_mcflow_mib"], f"peak_rss_{long_n}_mib": rlong["rss_after_mcflow_mib"],
               "growth_mib": rlong["rss_after_mcflow_mib"] - r120["rss_after_mcflow_mib"]}

    print(f"camera + track + depth, crossing scene {SIZE[0]}x{SIZE[1]}, 4 features (ball, box, 2 background"
          f" patches; panzoom, lighting 0.3, noise 2, H.264), one subprocess per run")
    print(tb.format_table(["run", "frames", "camera s", "track+depth s", "mcflow s", "CSRT s", "peak MiB",
                           "+MiB"], [fmt_run(k, r) for k, r in runs.items()]))
    for k, r in runs.items():
        for note in ([r["mcflow"]["error"]] if "mcflow" in r and r["mcflow"]["error"] else []) + r.get("mcflow", {}).get("notes", []):
            print(f"  {k}: mcflow {note}")
    print("  peak MiB: peak RSS of the run's process after mcflow; +MiB: that minus its RSS before mcflow started"
          " (after imports and opening the clip)")
    print(f"{feats} features, 120 frames: mcflow {tb.fmt(total, '.2f')} s "
          f"(target <= {TARGET_S:.0f} s: {'met' if total is not None and total <= TARGET_S else 'NOT met' if total else 'n/a'}),"
          f" CSRT {csrt_total:.2f} s on the same features (decode included)")
    load1 = os.getloadavg()
    print(f"  1-min load average {load0[0]:.1f} at start, {load1[0]:.1f} at end on {os.cpu_count()} CPUs"
          " (other work on the machine slows both methods alike)")
    if mem:
        per_frame = mem["growth_mib"] * 1024 / (long_n - 120)
        frame_kib = SIZE[0] * SIZE[1] * 3 / 1024
        print(f"peak RSS after mcflow: 120 frames {mem['peak_rss_120_mib']:.0f} MiB, {long_n} frames "
              f"{mem[f'peak_rss_{long_n}_mib']:.0f} MiB (growth {mem['growth_mib']:+.1f} MiB for {long_n // 120}x the "
              f"frames = {per_frame:.1f} KiB per extra frame; one RGB frame is {frame_kib:.0f} KiB)")
    result = {"benchmark": "track_speed", "quick": args.quick, "size": list(SIZE), "target_s": TARGET_S,
              "runs": runs, "four_features_seconds": total, "csrt_seconds_same_features": csrt_total,
              "memory": mem, "mcflow_missing": missing, "wall_s": time.perf_counter() - t_all,
              "load_average_at_end": os.getloadavg(), "load_average_at_start": load0,
              "workload": "one crossing scene: ball, box and two background patches",
              "machine": {"python": platform.python_version(), "cpu": platform.processor() or platform.machine()}}
    tb.write_json(args.out, result)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
