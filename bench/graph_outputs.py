"""Benchmark: the bytes every shipped graph writes, to show that a refactor changes none of them.

Each graph in ``graphs/`` runs end to end, in its own process and with an empty cache, on a short
clip: graphs with a synthetic source get ``--set source.frames=N`` (and a small size); graphs that
read a clip get a ``mcflow synth crossing`` clip with its outlines. Every file the graph writes
(each output path param it sets: writers' ``path``, ``depth.picture``; pointed into a scratch folder) is hashed with SHA-256. The table lists
graph, writer, file and digest; the JSON keeps them, and ``--against OLD.json`` compares a run with
an earlier one (for instance from before a change) and exits 1 when any file differs or is missing.

    python bench/graph_outputs.py [--frames 48] [--size 320x180] [--graphs graphs/*.yaml]
        [--out bench/results/graph_outputs.json] [--against OLD.json]
"""

from __future__ import annotations

import argparse
import hashlib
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
ENV = {**os.environ, "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}


def mcflow(*args: str) -> list[str]:
    return [sys.executable, "-m", "mcflow", *args]


def digests(root: Path) -> dict[str, str]:
    """SHA-256 of every file under ``root``, by path relative to it."""
    out = {}
    for p in sorted(root.rglob("*")):
        if p.is_file():
            out[str(p.relative_to(root))] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def out_params(g) -> list[tuple[str, str, str]]:
    """(node, param, path) of every output path the graph sets: writers' ``path`` and the like
    (``depth.picture``)."""
    from mcflow.op import path_kind

    found = []
    for node in g.order:
        for name, p in g.op(node).params.items():
            value = g.nodes[node].params.get(name, None if p.required else p.default)
            if path_kind(p.annotation) == "out" and value:
                found.append((node, name, str(value)))
    return found


def run_graph(graph: Path, frames: int, size: str, scratch: Path) -> dict:
    """Run one graph on a short clip; the digests of what each writer wrote."""
    from mcflow import load_graph

    work = scratch / graph.stem
    outs = work / "out"
    outs.mkdir(parents=True)
    g = load_graph(graph)
    width, height = (int(v) for v in size.split("x"))
    sets: list[str] = []
    source = g.nodes.get("source")
    if source is not None and source.op == "synthetic":
        sets += [f"source.frames={frames}", f"source.width={width}", f"source.height={height}"]
    elif source is not None and source.op == "read_video":
        clip, outlines = work / "clip.mp4", work / "outlines.json"
        synth = subprocess.run(
            mcflow("--cache", str(work / "synth-cache"), "synth", "crossing", "--frames", str(frames),
                   "--size", size, "--seed", "3", "-o", str(clip), "--outlines", str(outlines)),
            cwd=work, capture_output=True, text=True, env=ENV)
        if synth.returncode != 0:
            raise SystemExit(f"synth failed for {graph.name}:\n{synth.stderr}")
        sets += [f"source.path={clip}", f"track.outlines={outlines}"]
    writers = []
    for node, param, old in out_params(g):
        sets.append(f"{node}.{param}={outs / f'{node}.{param}' / Path(old).name}")
        (outs / f"{node}.{param}").mkdir()
        writers.append(f"{node}.{param}")
    cmd = mcflow("--cache", str(work / "cache"), "run", str(graph), "--quiet")
    for s in sets:
        cmd += ["--set", s]
    t0 = time.perf_counter()
    done = subprocess.run(cmd, cwd=work, capture_output=True, text=True, env=ENV)
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"{graph.name} failed ({done.returncode}):\n{done.stderr[-3000:]}")
    return {"graph": graph.name, "wall_s": round(wall, 2), "sets": sets,
            "files": {f"{node}/{name}": h for node in writers for name, h in digests(outs / node).items()}}


def compare(now: list[dict], then: list[dict]) -> list[str]:
    """Lines naming every file that differs between two runs (empty: identical)."""
    old = {(r["graph"], f): h for r in then for f, h in r["files"].items()}
    new = {(r["graph"], f): h for r in now for f, h in r["files"].items()}
    lines = []
    for key in sorted(old.keys() | new.keys()):
        if key not in new:
            lines.append(f"missing now: {key[0]} {key[1]}")
        elif key not in old:
            lines.append(f"new file:    {key[0]} {key[1]}")
        elif old[key] != new[key]:
            lines.append(f"differs:     {key[0]} {key[1]} ({old[key][:12]} -> {new[key][:12]})")
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=48)
    ap.add_argument("--size", default="320x180")
    ap.add_argument("--graphs", nargs="+", type=Path, default=sorted((REPO / "graphs").glob("*.yaml")))
    ap.add_argument("--out", type=Path, default=REPO / "bench" / "results" / "graph_outputs.json")
    ap.add_argument("--against", type=Path, help="an earlier run's JSON to compare with")
    args = ap.parse_args(argv)

    with tempfile.TemporaryDirectory(prefix="mcflow-graph-outputs-") as tmp:
        rows = []
        for graph in args.graphs:
            rows.append(run_graph(graph.resolve(), args.frames, args.size, Path(tmp)))
            print(f"  {graph.name}: {len(rows[-1]['files'])} files, {rows[-1]['wall_s']:.1f} s", file=sys.stderr)
    print(f"every shipped graph, {args.frames} frames at {args.size}, empty cache; SHA-256 of each file written")
    print(f"{'graph':>16} {'file':<34} sha256")
    for r in rows:
        for f, h in r["files"].items():
            print(f"{r['graph']:>16} {f:<34} {h[:16]}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    meta = {"frames": args.frames, "size": args.size, "python": platform.python_version(),
            "machine": platform.machine()}
    args.out.write_text(json.dumps({"meta": meta, "graphs": rows}, indent=1) + "\n")
    print(f"wrote {args.out}")
    if args.against:
        diff = compare(rows, json.loads(args.against.read_text())["graphs"])
        print("\n".join(diff) if diff else f"identical to {args.against}: every file, byte for byte")
        return 1 if diff else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
