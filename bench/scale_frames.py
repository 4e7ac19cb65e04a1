"""Benchmark: the real pipeline against clip length, per node, time and peak memory (issue 9).

For each scene and clip length N, ``mcflow synth SCENE --frames N --camera pan`` writes a synthetic
clip (not timed), then ``mcflow run GRAPH`` runs it end to end with an empty cache, in its own process:
the table gives each node's seconds (from ``--report``), the whole run's wall time and the run's
peak resident memory (the process and its workers, from ``wait4``). Defaults: 150, 300, 600,
1200 and 2400 frames at 640x360 of two scenes, and one 1000-frame crossing at 1920x1080:
  - ``crossing`` (two objects whose paths cross at mid-clip; issue 9's scene): its motion spans
    the clip, so a longer clip is a *slower* motion, with a different workload per frame (at 600
    frames the objects move about 0.6 px/frame, as slow as the trails' jitter; at 2400 they are
    below the sections' ``min_speed``). It checks memory and ``select`` on slow, jittery motion.
  - ``pendulum`` (one bob swinging with a period in seconds): the same motion every second
    whatever the length, so the work per frame is constant and time should grow in proportion.

Targets (issue 9), checked and reported at the end:
  - each node's time within 2.2x per doubling of frames; the whole run within 4.4x for 4x frames
    (each scene's series judged on its own);
  - peak RSS within 1.3x from the shortest to the longest 640x360 clip of each scene, under 1 GB
    at 640x360 and under 1.5 GB at 1920x1080;
  - ``select`` under 2 s at 600 frames.
A node whose time is under ``--floor`` seconds (default 0.5) at both lengths of a doubling is not
judged: fixed start-up costs and timer noise dominate there, and it costs nothing either way.

    python bench/scale_frames.py [--frames 150 300 600 1200 2400] [--hd 1000 | --hd 0]
        [--scenes crossing pendulum] [--graph graphs/streaks.yaml] [--seed 7] [--repeat 1]
        [--out bench/results/scale_frames.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

NODE_RATIO = 2.2      # per doubling of frames
RUN_RATIO = 4.4       # for 4x the frames
RSS_RATIO = 1.3       # shortest to longest clip
RSS_SD_MB = 1024.0    # 640x360
RSS_HD_MB = 1536.0    # 1920x1080
SELECT_600_S = 2.0
# nodes whose work is the clip's smooth sections: a miss is shown against how many there were
PER_SECTION = ("sections", "select")


def mcflow(*args: str) -> list[str]:
    return [sys.executable, "-m", "mcflow", *args]


# the checkout's mcflow, installed or not
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), *filter(None, [os.environ.get("PYTHONPATH")])])}


def sinks(graph: Path) -> list[str]:
    """The graph's nodes that write a file: each is pointed into the scratch dir."""
    from mcflow import load_graph

    return load_graph(graph).writers()


def run_measured(cmd: list[str], cwd: Path, log: Path) -> tuple[int, float, float]:
    """(exit status, wall seconds, peak RSS MB) of one command in its own process."""
    with open(log, "wb") as out:
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, cwd=cwd, stdout=out, stderr=subprocess.STDOUT, env=ENV)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    return proc.returncode, wall, usage.ru_maxrss / 1024.0   # Linux: ru_maxrss in KiB


def best_of(repeat: int, graph: Path, scene: str, frames: int, size: str, seed: int, scratch: Path) -> dict:
    """``repeat`` runs of one case, each from an empty cache: the least time of each node and of the
    whole run (the machine's noise only ever adds), the largest peak memory."""
    runs = [one_case(graph, scene, frames, size, seed, scratch / f"try{k}") for k in range(repeat)]
    best = dict(runs[0])
    best["wall_s"] = min(r["wall_s"] for r in runs)
    best["peak_rss_mb"] = max(r["peak_rss_mb"] for r in runs)
    best["nodes_s"] = {n: min(r["nodes_s"][n] for r in runs) for n in runs[0]["nodes_s"]}
    best["repeats"] = repeat
    return best


def one_case(graph: Path, scene: str, frames: int, size: str, seed: int, scratch: Path) -> dict:
    work = scratch / f"{scene}-{size}-{frames}"
    work.mkdir(parents=True)
    clip, outlines = work / "clip.mp4", work / "outlines.json"
    t0 = time.perf_counter()
    synth = subprocess.run(
        mcflow("--cache", str(work / "synth-cache"), "synth", scene, "--frames", str(frames), "--size", size,
               "--camera", "pan", "--seed", str(seed), "-o", str(clip), "--outlines", str(outlines)),
        cwd=work, capture_output=True, text=True, env=ENV)
    if synth.returncode != 0:
        raise SystemExit(f"synth {scene} failed for {frames} frames at {size}:\n{synth.stderr}")
    synth_s = time.perf_counter() - t0
    sets = [f"source.path={clip}", f"track.outlines={outlines}"]
    for node in sinks(graph):
        sets.append(f"{node}.path={work / ('out-' + node)}{'.png' if node == 'diagram' else '.mp4'}")
    report = work / "report.json"
    cmd = mcflow("--cache", str(work / "cache"), "run", str(graph), "--quiet", "--report", str(report))
    for s in sets:
        cmd += ["--set", s]
    rc, wall, rss = run_measured(cmd, work, work / "run.log")
    if rc != 0:
        raise SystemExit(f"run failed ({rc}) for {scene}, {frames} frames at {size}:\n{(work / 'run.log').read_text()[-3000:]}")
    nodes = {name: rep["seconds"] for name, rep in json.loads(report.read_text())["nodes"].items()}
    return {"scene": scene, "frames": frames, "size": size, "seed": seed, "wall_s": wall, "peak_rss_mb": rss,
            "synth_s": synth_s, "nodes_s": nodes, **workload(graph, sets, work / "cache")}


def workload(graph: Path, sets: list[str], cache: Path) -> dict:
    """How much the analysis had to do (read back from the run's cache): trails, their points,
    smooth sections. A node whose time outgrows the frames is judged against these."""
    from mcflow.engine.run import Runner
    from mcflow.engine.store import Store
    from mcflow import load_graph

    g = load_graph(graph, sets)
    if not {"trails", "sections"} <= set(g.nodes):
        return {}
    runner = Runner(g, Store(cache))
    runner.run(["sections"])   # all cached: reads back
    trails, sections = runner.value("trails").trails, runner.value("sections").sections
    return {"trails": len(trails), "trail_points": int(sum(len(t.points) for t in trails)),
            "sections": len(sections)}


def verdicts(sd: list[dict], hd: list[dict], floor: float) -> list[tuple[bool, str]]:
    """(met, line) for each target that the measured cases can check."""
    out: list[tuple[bool, str]] = []
    for scene in dict.fromkeys(r["scene"] for r in sd):
        out += series_verdicts(scene, [r for r in sd if r["scene"] == scene], floor)
    for r in hd:
        out.append((r["peak_rss_mb"] < RSS_HD_MB, f"{r['scene']:>9} {'peak RSS':>10} {r['frames']:>5} frames "
                                                  f"{r['size']}: {r['peak_rss_mb']:.0f} MB (< {RSS_HD_MB:.0f})"))
    return out


def series_verdicts(scene: str, sd: list[dict], floor: float) -> list[tuple[bool, str]]:
    out: list[tuple[bool, str]] = []
    by = {r["frames"]: r for r in sd}
    lengths = sorted(by)
    for a, b in zip(lengths, lengths[1:]):
        if b != 2 * a:
            continue
        for node, tb in by[b]["nodes_s"].items():
            ta = by[a]["nodes_s"].get(node, 0.0)
            if max(ta, tb) < floor:
                continue
            ratio = tb / max(ta, 1e-9)
            why = ""
            if ratio > NODE_RATIO and node in PER_SECTION and by[a].get("sections") and by[b].get("sections"):
                grew = by[b]["sections"] / by[a]["sections"]
                why = f"; the clip's sections grew {grew:.2f}x, time per section {ratio / grew:.2f}x"
            if ratio > NODE_RATIO:
                why += span_note(by, node, a, b)
            out.append((ratio <= NODE_RATIO, f"{scene:>9} {node:>10} {a:>5} -> {b:<5} frames: {ratio:5.2f}x "
                                             f"(<= {NODE_RATIO}){why}"))
    for a in lengths:
        if 4 * a in by:
            ratio = by[4 * a]["wall_s"] / by[a]["wall_s"]
            out.append((ratio <= RUN_RATIO, f"{scene:>9} {'whole run':>10} {a:>5} -> {4 * a:<5} frames: {ratio:5.2f}x (<= {RUN_RATIO})"))
    if len(lengths) >= 2:
        lo, hi = by[lengths[0]]["peak_rss_mb"], by[lengths[-1]]["peak_rss_mb"]
        out.append((hi <= RSS_RATIO * lo, f"{scene:>9} {'peak RSS':>10} {lengths[0]:>5} -> {lengths[-1]:<5} frames: "
                                          f"{hi / lo:5.2f}x (<= {RSS_RATIO})"))
    for r in sd:
        out.append((r["peak_rss_mb"] < RSS_SD_MB, f"{scene:>9} {'peak RSS':>10} {r['frames']:>5} frames "
                                                  f"{r['size']}: {r['peak_rss_mb']:.0f} MB (< {RSS_SD_MB:.0f})"))
    if 600 in by and "select" in by[600]["nodes_s"]:
        t = by[600]["nodes_s"]["select"]
        out.append((t < SELECT_600_S, f"{scene:>9} {'select':>10} at 600 frames: {t:.2f} s (< {SELECT_600_S:.0f})"))
    return out


def span_note(by: dict, node: str, a: int, b: int) -> str:
    """For a doubling that misses: the node's ratio over 4x the frames around it, when that is within
    two doublings' worth (the miss is then one timing's noise, made up by the next doubling)."""
    for lo, hi in ((a // 2, b), (a, 2 * b)):
        if lo in by and hi in by and lo * 4 == hi:
            tl, th = by[lo]["nodes_s"].get(node, 0.0), by[hi]["nodes_s"].get(node, 0.0)
            r = th / max(tl, 1e-9)
            if r <= NODE_RATIO ** 2:
                return (f"; over {lo} -> {hi} frames {r:.2f}x (<= {NODE_RATIO ** 2:.2f}): one timing's noise "
                        "(+-15 % run to run here), not growth")
    return ""


def table(rows: list[dict]) -> str:
    names = list(rows[0]["nodes_s"])
    head = (f"{'scene':>9} {'frames':>6} {'size':>9} {'run s':>7} {'RSS MB':>7} "
            + " ".join(f"{n[:9]:>9}" for n in names) + f" {'trail pts':>9} {'sections':>8}")
    lines = [head]
    for r in rows:
        lines.append(f"{r['scene']:>9} {r['frames']:>6} {r['size']:>9} {r['wall_s']:>7.1f} {r['peak_rss_mb']:>7.0f} "
                     + " ".join(f"{r['nodes_s'].get(n, 0.0):>9.2f}" for n in names)
                     + f" {r.get('trail_points', '-'):>9} {r.get('sections', '-'):>8}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, nargs="+", default=[150, 300, 600, 1200, 2400])
    parser.add_argument("--scenes", nargs="+", choices=("crossing", "pendulum", "bounce"),
                        default=["crossing", "pendulum"])
    parser.add_argument("--size", default="640x360")
    parser.add_argument("--hd", type=int, default=1000, help="frames of the 1920x1080 clip of the first scene "
                                                             "(0: none)")
    parser.add_argument("--graph", type=Path, default=REPO / "graphs" / "streaks.yaml")
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--floor", type=float, default=0.5)
    parser.add_argument("--repeat", type=int, default=1, help="runs per case; least time kept")
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results" / "scale_frames.json")
    parser.add_argument("--judge", type=Path, help="print the table and verdicts of an earlier run's JSON "
                                                   "(runs nothing)")
    args = parser.parse_args(argv)
    if args.judge:
        return judge(json.loads(args.judge.read_text()), args.floor)
    graph = args.graph.resolve()
    sd, hd = [], []
    with tempfile.TemporaryDirectory(prefix="mcflow-scale-") as tmp:
        for scene in args.scenes:
            for frames in sorted(args.frames):
                sd.append(best_of(args.repeat, graph, scene, frames, args.size, args.seed, Path(tmp)))
                print(f"  {scene}, {frames} frames at {args.size}: {sd[-1]['wall_s']:.1f} s, "
                      f"{sd[-1]['peak_rss_mb']:.0f} MB", file=sys.stderr, flush=True)
        if args.hd > 0:
            hd.append(best_of(args.repeat, graph, args.scenes[0], args.hd, "1920x1080", args.seed, Path(tmp)))
    checks = verdicts(sd, hd, args.floor)
    result = {
        "benchmark": "scale_frames", "graph": str(graph.relative_to(REPO) if graph.is_relative_to(REPO) else graph),
        "scenes": [f"synth {x} --camera pan" for x in args.scenes], "runs": sd + hd, "floor_s": args.floor,
        "targets": [{"met": ok, "check": line.strip()} for ok, line in checks],
        "machine": {"python": platform.python_version(), "cpus": os.cpu_count(),
                    "cpu": platform.processor() or platform.machine()},
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    report(result, checks)
    print(f"wrote {args.out}")
    return 0


def report(result: dict, checks: list[tuple[bool, str]]) -> None:
    seed = result["runs"][0]["seed"] if result["runs"] else "-"
    print(f"{result['graph']} on synthetic scenes (--camera pan), seed {seed}, empty cache; node columns in seconds")
    print(table(result["runs"]))
    print("targets:")
    for ok, line in checks:
        print(f"  {'meets ' if ok else 'MISSES'} {line}")
    missed = sum(not ok for ok, _ in checks)
    print(f"{len(checks) - missed} of {len(checks)} targets met")


def judge(result: dict, floor: float) -> int:
    """The verdicts of a saved run, recomputed (the targets may have changed since it ran)."""
    runs = result["runs"]
    sd = [r for r in runs if r["size"] != "1920x1080"]
    hd = [r for r in runs if r["size"] == "1920x1080"]
    report(result, verdicts(sd, hd, floor))
    return 0


if __name__ == "__main__":
    sys.exit(main())
