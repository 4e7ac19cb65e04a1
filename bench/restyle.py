"""Restyling against the video codec: the I/O floor and every kind of rerun, in one run (issue 14).

    python bench/restyle.py                      # 300 frames at 1280x720, 2 features (several minutes)
    python bench/restyle.py --frames 60 --size 640x360     # a quick look

A synthetic clip (`mcflow synth crossing`, two balls crossing under a panning camera) is written
as H.264; a graph runs the whole per-frame path on it (camera, tracking, depth, collisions, trails,
sections, H-filter, plate, occlusion buffer, then per frame render -> cell composite with squash
and stretch -> write). Measured, each as a fresh `mcflow run` process on one cache:

- the I/O floor: decode the clip and encode as many frames with the writer's own settings
  (mcflow's reader and writer: libx264 at write_video's default preset and crf), in this process;
- the first full run, a no-op rerun (and `python -c pass` for the interpreter's start-up);
- a restyle of one render param (twice; once more with ``-j 1``, no helper process); a keyframe edit touching frames 100-130 only (the render node
  must compute exactly those 31 frames: read from `--report`); a switch of preset; `--preview`.

Prints a table and writes bench/results/restyle.json (with each run's per-node seconds). Each run's
CPU seconds (its process and helpers) are printed beside its wall time, with the least wall time
that work can take on this machine's cores: a speed target not met is said to be so, and whether
the work itself is too much for the cores or the stages wait on each other.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
GRAPH = """\
mcflow: 1
description: bench/restyle.py - every cue on two crossing balls
style:
  base: bounce
  ghost: {enabled: true, interval: 3, opacity: 0.6}
  echo: {enabled: true, count: 2, interval: 6, opacity: 0.35, decay: 0.5}
nodes:
  source:    {op: read_video, params: {path: clip.mp4}}
  camera:    {op: camera, inputs: {frames: source}}
  track:     {op: track, inputs: {frames: source, camera: camera}, params: {outlines: outlines.json}}
  depth:     {op: depth, inputs: {track: track}}
  collisions: {op: collisions, inputs: {track: track}}
  trails:    {op: trails, inputs: {track: track}}
  sections:  {op: sections, inputs: {trails: trails}}
  select:    {op: select, inputs: {sections: sections}}
  background: {op: background, inputs: {frames: source, track: track}}
  occlusion: {op: occlusion, inputs: {frames: source, track: track, background: background}}
  render:    {op: render, inputs: {frames: source, select: select, track: track, depth: depth, occlusion: occlusion,
                                collisions: collisions}}
  composite: {op: composite, inputs: {frames: source, layer: render, background: background, track: track, depth: depth,
                                      occlusion: occlusion, collisions: collisions}, params: {mode: cells}}
  write:     {op: write_video, inputs: {frames: composite}, params: {path: out.mp4}}
"""
ANALYSIS = ("source", "camera", "track", "depth", "collisions", "trails", "sections", "select", "background",
            "occlusion")


def io_floor(clip: Path, out: Path) -> float:
    """Decode ``clip`` with mcflow's reader and encode its frames with write_video's own writer and
    default settings (libx264, its crf and preset, BT.709 conversion), as one loop."""
    from mcflow.io import VideoWriter, open_frames
    from mcflow.nodes import all_ops

    d = {k: p.default for k, p in all_ops()["write_video"].params.items()}
    t0 = time.perf_counter()
    with open_frames(clip) as src:
        i = src.info
        with VideoWriter(out, i.width, i.height, i.fps, crf=d["crf"], preset=d["preset"]) as w:
            for img in src:
                w.write(img)
    return time.perf_counter() - t0


def cpu_self() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def cpu_children() -> float:
    """CPU seconds of every finished child process (and of their helpers, which they waited for)."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


# Every process this bench starts caches bytecode, as a Python install does, in the bench's own temporary
# folder (set in main); where the environment turns bytecode caching off (PYTHONDONTWRITEBYTECODE), each
# `mcflow run` of an editable install would compile mcflow's modules again (about 0.2-0.3 s here).
ENV = dict(os.environ)
NO_BYTECODE = ENV.pop("PYTHONDONTWRITEBYTECODE", None)


def timed(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=ENV)
    return time.perf_counter() - t0


def run(cwd: Path, *args: str) -> tuple[float, dict, float]:
    """(wall seconds, the report's nodes, CPU seconds of the run and its helper processes)."""
    rep = cwd / "r.json"
    rep.unlink(missing_ok=True)
    c0, t0 = cpu_children(), time.perf_counter()
    subprocess.run([sys.executable, "-m", "mcflow", "run", "g.yaml", "-q", "--report", "r.json", *args],
                   cwd=cwd, check=True, env=ENV)
    return time.perf_counter() - t0, json.loads(rep.read_text())["nodes"], cpu_children() - c0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--size", default="1280x720")
    args = ap.parse_args()
    rows: list[dict] = []
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        ENV["PYTHONPYCACHEPREFIX"] = str(d / "pycache")
        subprocess.run([sys.executable, "-m", "mcflow", "synth", "crossing", "--frames", str(args.frames),
                        "--size", args.size, "--camera", "pan", "-o", "clip.mp4", "--outlines", "outlines.json"],
                       cwd=d, check=True, capture_output=True, env=ENV)
        (d / "g.yaml").write_text(GRAPH)
        floors, floor_cpu = [], []
        for i in range(3):
            c0 = cpu_self()
            floors.append(io_floor(d / "clip.mp4", d / f"floor{i}.mp4"))
            floor_cpu.append(cpu_self() - c0)
        floor = statistics.median(floors)
        cores = os.cpu_count() or 1
        bare = statistics.median(timed([sys.executable, "-c", "pass"]) for _ in range(5))

        def row(name, secs, nodes, cpu, target=None, ok=None):
            recomputed = [n for n in ANALYSIS if nodes[n]["status"] != "cached"]
            r = {"run": name, "seconds": secs, "x_floor": secs / floor, "analysis_recomputed": recomputed,
                 "cpu_s": cpu, "cpu_bound_s": cpu / cores,
                 "render_frames": nodes["render"]["frames_computed"],
                 "nodes_s": {n: v["seconds"] for n, v in nodes.items()}, "target": target}
            r["met"] = None if ok is None else bool(ok(r))
            rows.append(r)

        def fast(r):
            return r["x_floor"] <= 1.3 and not r["analysis_recomputed"]

        row("first full run", *run(d))
        noops = sorted((run(d) for _ in range(3)), key=lambda x: x[0])   # the median by wall time
        row("no-op rerun", *noops[1], f"<= {bare + 0.5:.2f} s (start-up + 0.5)",
            lambda r: r["seconds"] <= bare + 0.5)
        for w in (9, 10):
            row(f"restyle: streak.width={w}", *run(d, "--set", f"style.streak.width={w}"), "<= 1.3x floor", fast)
        row("restyle, -j 1: streak.width=11", *run(d, "-j", "1", "--set", "style.streak.width=11"))
        w = 11.0
        kf = (f"style.streak.width=[{{frame: 0, value: {w}}}, {{frame: 99, value: {w}}}, "
              f"{{frame: 100, value: 14, ease: hold}}, {{frame: 130, value: 14}}, {{frame: 131, value: {w}, ease: hold}}]")
        row("keyframe edit, frames 100-130", *run(d, "--set", kf), "render computes 31 frames",
            lambda r: r["render_frames"] == 31 and not r["analysis_recomputed"])
        row("preset switch: style=ghosts", *run(d, "--set", "style=ghosts"), "<= 1.3x floor", fast)
        row("--preview (half size, veryfast)", *run(d, "--set", "style=ghosts", "--preview"))
    print(f"clip: {args.frames} frames at {args.size}, 2 features; I/O floor (decode + encode with mcflow's reader "
          f"and writer, write_video's defaults) {floor:.2f} s (median of {', '.join(f'{f:.2f}' for f in floors)}); "
          f"interpreter start-up {bare:.3f} s")
    if NO_BYTECODE:
        print("(PYTHONDONTWRITEBYTECODE is set here: the runs above cached bytecode in the bench's temporary "
              "folder regardless, as an installed mcflow has it)")
    print(f"the floor used {statistics.median(floor_cpu):.1f} CPU-s; 'CPU-s': the run's processes' CPU "
          f"seconds; 'CPU-s / {cores}': the least wall time that work can take on this machine's {cores} cores")
    print(f"{'run':34} {'seconds':>8} {'x floor':>8} {'CPU-s':>7} {f'CPU-s / {cores}':>10} {'render fr':>9} "
          f"{'analysis redone':>15}  {'target':30} per node (s)")
    for r in rows:
        per = " ".join(f"{n}={s:.1f}" for n, s in r["nodes_s"].items() if s >= 0.05)
        verdict = "" if r["met"] is None else f"{r['target']}: {'met' if r['met'] else 'NOT met'}"
        print(f"{r['run']:34} {r['seconds']:8.2f} {r['x_floor']:8.2f} {r['cpu_s']:7.1f} {r['cpu_bound_s']:10.2f} "
              f"{r['render_frames']:9d} {len(r['analysis_recomputed']):15d}  {verdict:30} {per}")
    for r in rows:   # why a speed target is not met: the work itself, or time lost waiting
        if r["met"] is False and r["target"] == "<= 1.3x floor":
            b, idle = r["cpu_bound_s"] / floor, r["seconds"] - r["cpu_bound_s"]
            fits = "within the target" if b <= 1.3 else "more than the target allows, however well it overlaps"
            why = (f"its work alone, {r['cpu_s']:.1f} CPU-s, takes at least {r['cpu_bound_s']:.1f} s on {cores} cores "
                   f"({b:.2f}x the floor: {fits}); "
                   f"the other {idle:.1f} s the cores were not both busy (start-up, stages waiting on each other)")
            print(f"NOT met, {r['run']}: {why}")
    out = REPO / "bench" / "results"
    out.mkdir(parents=True, exist_ok=True)
    (out / "restyle.json").write_text(json.dumps(
        {"frames": args.frames, "size": args.size, "io_floor_s": floor, "io_floors_s": floors,
         "io_floor_cpu_s": floor_cpu, "cores": cores, "interpreter_s": bare,
         "runs": rows},
        indent=2) + "\n")


if __name__ == "__main__":
    main()
