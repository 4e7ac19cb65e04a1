"""Scaling out (issue 15): the demo pipeline at 720p on one core, a process pool and Dask; Dask's cost per
task; a simulated many-worker run; frames/s for 10 and 100 machines worked out on paper.

    python bench/scale.py                          # 48 frames at 1280x720, 8 simulated workers (minutes)
    python bench/scale.py --frames 24 --workers 4  # a quick look

1. **Frames/s.** The demo graph (graphs/demo.yaml) at the chosen size runs once to fill a cache (the
   analysis). Then each executor restyles it (`--set style.streak.width=...`: render, composite and
   write recompute), as a fresh `mcflow run` process: `-j 1` (serial, streamed), `--executor process
   -j 2`, `--executor dask -j 2` (its local cluster's start included). Frames/s is frames over the
   run's wall time; the outputs must be byte-identical.
2. **Dask's cost per task.** On a 2-worker local cluster, one task of 16 render frames at 720p: its
   round trip from the client against the time it spends in the worker; and the round trip of a task
   that does nothing. Target: the difference under 5 % of the chunk's render time.
3. **A simulated many-worker run.** `--workers` local worker processes (8 by default, on this
   machine's cores) each take an equal share of the render frames, then of the composite frames, as tasks of the engine's own
   `compute_frames`. Each worker's CPU seconds are split, as the engine counts them per frame
   (``mcflow.engine.worker.frame_stats``), between reading inputs from the store, computing and
   storing frames; the rest of the workers' wall time is scheduling and waiting (here mostly
   waiting for a core).
4. **On paper.** Frames/s for 10 and 100 machines like this one, from those shares: the per-frame
   work divides among the machines' cores; the driver's own share (the one video encoder, the
   records) does not; Dask's scheduler passes a bounded number of tasks per second. Assumptions
   printed with the figures.
5. **A first run**, analysis included, of `graphs/streaks.yaml` on a synthetic clip of two balls
   (`--first-frames`, 96 by default), per executor: on Dask and the process pool the two features
   are tracked as tasks of their own, `sections` fits its trails in tasks, and on Dask the nodes fed
   by `track` run side by side.

Prints tables and writes bench/results/scale.json.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
ENV = dict(os.environ)


def mcflow_run(cwd: Path, cache: str, *args: str) -> tuple[float, dict]:
    """Wall seconds of one `mcflow run g.yaml ARGS` process on cache folder ``cache``, and its report."""
    t0 = time.perf_counter()
    report = f"report-{cache}.json"   # one per cache: a report is the file of the cache that wrote it
    subprocess.run([sys.executable, "-m", "mcflow", "run", "g.yaml", "-q", "--cache", cache,
                    "--report", report, *args], cwd=cwd, check=True, env=ENV)
    wall = time.perf_counter() - t0
    return wall, json.loads((cwd / report).read_text())


def timed_task(task):
    """Run one frame task in a worker: its results and the seconds it took there."""
    from mcflow.engine.worker import compute_frames

    t0 = time.perf_counter()
    out = compute_frames(task)
    return out, time.perf_counter() - t0


def nothing(i):
    return i


def worker_stats():
    from mcflow.engine.worker import frame_stats

    return frame_stats(reset=True)


def node_tasks(d: Path, sets: list[str], node: str, per_task: int):
    """Per-frame node ``node``'s frames as tasks of ``per_task`` frames (its inputs are cached in d/cache0)."""
    from mcflow import load_graph
    from mcflow.engine.run import Runner
    from mcflow.engine.store import Store

    graph = load_graph(d / "g.yaml", sets)
    runner = Runner(graph, Store(d / "cache0"))
    runner.run([src for src in graph.nodes[node].inputs.values()])
    planned = runner.plan(node, runner.data)
    [one] = runner.frame_tasks(node, planned, [0])
    n = len(planned.frame_keys)
    frames = [(t, *planned.frame_params[t]) for t in range(n)]
    return [dataclasses.replace(one, frames=tuple(frames[i:i + per_task])) for i in range(0, n, per_task)]


def median_of(fn, n: int) -> float:
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return statistics.median(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", type=int, default=48)
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--workers", type=int, default=8, help="worker processes of the simulated run")
    ap.add_argument("--first-frames", type=int, default=96,
                    help="frames of the first-run comparison (two features, analysis included; 0: skip it)")
    ap.add_argument("--out", default=str(REPO / "bench" / "results" / "scale.json"))
    args = ap.parse_args()
    w, h = (int(v) for v in args.size.split("x"))
    sets = [f"source.width={w}", f"source.height={h}", f"source.frames={args.frames}"]
    cores = os.cpu_count() or 1
    result: dict = {"frames": args.frames, "size": args.size, "cores": cores}
    import distributed

    with tempfile.TemporaryDirectory(prefix="mcflow-scale-") as tmp:
        d = Path(tmp)
        ENV["PYTHONPYCACHEPREFIX"] = str(d / "pycache")   # as an installed mcflow has its bytecode
        shutil.copy(REPO / "graphs" / "demo.yaml", d / "g.yaml")
        set_args = [a for s in sets for a in ("--set", s)]
        first, _ = mcflow_run(d, "cache0", *set_args, "-j", "1", "-o", "first.mp4")
        print(f"first run (the analysis, serial): {first:.1f} s for {args.frames} frames at {args.size}")

        # 1. frames/s per executor: each restyles its own copy of the analysed cache, to the same style
        rows = []
        for i, (name, extra) in enumerate([("serial (-j 1, streamed)", ["-j", "1"]),
                                           ("process x2", ["--executor", "process", "-j", "2"]),
                                           ("dask x2 (local cluster)", ["--executor", "dask", "-j", "2"])]):
            shutil.copytree(d / "cache0", d / f"cache{i + 1}")
            out = f"out{i}.mp4"
            wall, rep = mcflow_run(d, f"cache{i + 1}", *set_args, "--set", "style.streak.width=9", "-o", out, *extra)
            nodes = rep["nodes"]
            outside = wall - sum(v["seconds"] for v in nodes.values())   # start-up: the interpreter, a cluster
            rows.append({"executor": name, "wall_s": round(wall, 2), "fps": round(args.frames / wall, 2),
                         "outside_nodes_s": round(outside, 2),
                         **{f"{n}_s": round(nodes[n]["seconds"], 2) for n in ("render", "composite", "write")},
                         "render_frames": nodes["render"]["frames_computed"], "output": out})
        identical = all((d / r["output"]).read_bytes() == (d / "out0.mp4").read_bytes() for r in rows)
        assert all(r["render_frames"] == args.frames for r in rows), rows
        print(f"\n1. Frames/s of a restyle (render, composite, write: {args.frames} frames at {args.size})\n")
        print(f"{'executor':26s} {'wall s':>7s} {'frames/s':>9s} {'render s':>9s} {'composite s':>12s} {'write s':>8s} "
              f"{'outside nodes s':>16s}")
        for r in rows:
            print(f"{r['executor']:26s} {r['wall_s']:7.2f} {r['fps']:9.2f} {r['render_s']:9.2f} "
                  f"{r['composite_s']:12.2f} {r['write_s']:8.2f} {r['outside_nodes_s']:16.2f}")
        print("(node seconds from --report; streamed, serial's overlap, so 'outside nodes' can be below 0; "
              "the rest is start-up: the interpreter and imports, and for dask the local cluster)")
        print(f"outputs of process x2 and dask x2 byte-identical to serial: {identical}")
        result["executors"] = rows
        result["identical"] = identical

        # 2. Dask's cost per task
        tasks16 = node_tasks(d, sets, "render", 16)
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                      silence_logs=50) as cluster, distributed.Client(cluster) as client:
            client.run(lambda: sys.path.insert(0, str(REPO)))
            t0 = time.perf_counter()
            client.submit(timed_task, tasks16[0], pure=False).result()   # the worker's GL context, its caches
            cold = time.perf_counter() - t0
            trips, inside = [], []
            for _ in range(3):
                t0 = time.perf_counter()
                _, secs = client.submit(timed_task, tasks16[0], pure=False).result()
                trips.append(time.perf_counter() - t0)
                inside.append(secs)
            trip, work = statistics.median(trips), statistics.median(inside)
            noop = median_of(lambda: client.submit(nothing, 1, pure=False).result(), 30)
            t0 = time.perf_counter()
            client.gather(client.map(nothing, range(1000), pure=False))
            per_task_many = (time.perf_counter() - t0) / 1000
        overhead = trip - work
        warm_up = cold - trip
        share = overhead / work
        print(f"\n2. Dask's cost per task (one task of 16 render frames at {args.size}, 2 workers)\n")
        print(f"render of the chunk in the worker   {work * 1000:9.1f} ms")
        print(f"round trip seen by the client       {trip * 1000:9.1f} ms")
        print(f"Dask's cost (round trip - work)     {overhead * 1000:9.1f} ms = {100 * share:.2f} % "
              f"(target < 5 %: {'met' if share < 0.05 else 'NOT met'})")
        print(f"a fresh worker's first task, more   {warm_up * 1000:9.1f} ms (imports, GL context, inputs read)")
        print(f"an empty task, one at a time        {noop * 1000:9.1f} ms")
        print(f"an empty task, 1000 in flight       {per_task_many * 1000:9.2f} ms each "
              f"({1 / per_task_many:.0f} tasks/s)")
        result["task_cost"] = {"chunk_work_s": work, "round_trip_s": trip, "overhead_s": overhead,
                               "overhead_share": share, "empty_task_s": noop, "empty_task_in_flight_s": per_task_many,
                               "first_task_extra_s": warm_up}

        # 3. a simulated many-worker run
        n = args.workers
        per = -(-args.frames // n)
        jobs = {node: node_tasks(d, sets, node, per) for node in ("render", "composite")}
        stats, walls = {}, {}
        with distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                                      silence_logs=50) as cluster, distributed.Client(cluster) as client:
            client.run(lambda: sys.path.insert(0, str(REPO)))
            for node, tasks in jobs.items():
                client.gather(client.map(timed_task, tasks, pure=False))   # warm: contexts, caches
                client.run(worker_stats)
                t0 = time.perf_counter()
                client.gather(client.map(timed_task, tasks, pure=False))
                walls[node] = time.perf_counter() - t0
                got = list(client.run(worker_stats).values())
                stats[node] = {k: sum(s[k] for s in got) for k in ("read_s", "compute_s", "write_s", "frames")}
        print(f"\n3. Simulated run: {n} workers on {cores} cores, {per} frames each, render then composite\n")
        print(f"{'':36s} {'render':>16s} {'composite':>16s}")
        for k, label in (("read_s", "reading inputs from the store"), ("compute_s", "computing"),
                         ("write_s", "encoding and storing frames")):
            print(f"  {label:34s} " + " ".join(f"{1000 * stats[nd][k] / max(1, stats[nd]['frames']):8.1f} ms "
                                             f"{100 * stats[nd][k] / (n * walls[nd]):4.1f}%" for nd in jobs))
        rest = {nd: n * walls[nd] - sum(stats[nd][k] for k in ("read_s", "compute_s", "write_s")) for nd in jobs}
        print(f"  {'scheduling and waiting (for a core)':34s} " + " ".join(
            f"{'':8s}    {100 * rest[nd] / (n * walls[nd]):4.1f}%" for nd in jobs))
        print(f"  {'wall':34s} " + " ".join(f"{walls[nd]:8.2f} s      " for nd in jobs))
        print("  (CPU ms per frame, and the share of the workers' wall time; with more workers than cores the rest "
              "is mostly waiting for a core)")
        result["simulated"] = {"workers": n, "walls_s": walls, "stats": stats}

        # 4. on paper
        cpu_frame = sum(stats[nd][k] for nd in jobs for k in ("read_s", "compute_s", "write_s")) / args.frames
        per_task = overhead   # Dask's own cost per task (measured with 2 workers)
        dask_row = rows[2]
        encoder = dask_row["write_s"] / args.frames     # the one encoder, in the driver
        fixed = 2 * warm_up                             # each per-frame node warms every worker once
        sched = 1 / per_task_many                       # tasks/s the scheduler passes

        def wall(frames: int, machines: int) -> float:
            tasks = 2 * -(-frames // 16)
            work = frames * cpu_frame / (machines * cores) + tasks * per_task / (machines * cores)
            return max(work, tasks / sched) + fixed + frames * encoder

        model_1 = wall(args.frames, 1)
        measured_1 = dask_row["render_s"] + dask_row["composite_s"] + dask_row["write_s"]
        print("\n4. On paper: frames/s of a restyle (render, composite, write) on M machines like this one "
              f"({cores} cores each; tasks of 16 frames)\n")
        print(f"per-frame CPU on the workers {cpu_frame * 1000:.0f} ms (render and composite: reads, work, stores); "
              f"Dask {per_task * 1000:.1f} ms a task; a fresh worker's first task {warm_up:.2f} s more, per node")
        print(f"the encoder, in the driver: {encoder * 1000:.0f} ms a frame, so never more than {1 / encoder:.0f} frames/s; "
              f"the scheduler: {sched:.0f} tasks/s")
        print(f"check, M = 1, {args.frames} frames: the model gives {model_1:.1f} s; the dask x2 run took "
              f"{measured_1:.1f} s in those nodes")
        est = {}
        print(f"\n{'machines':>9s} " + " ".join(f"{f'{f} frames':>12s}" for f in (args.frames, 300, 3000)))
        for m in (1, 10, 100):
            est[m] = {f: f / wall(f, m) for f in (args.frames, 300, 3000)}
            print(f"{m:9d} " + " ".join(f"{est[m][f]:8.1f} f/s" for f in (args.frames, 300, 3000)))
        print("(assumes the store keeps up: a frame is a few hundred KB each way; on a shared folder or object "
              "store its bandwidth is the next limit; the analysis is cached)")
        result["paper"] = {"cpu_per_frame_s": cpu_frame, "dask_per_task_s": per_task, "encoder_per_frame_s": encoder,
                           "first_task_extra_s": warm_up, "scheduler_tasks_per_s": sched,
                           "model_m1_s": model_1, "measured_m1_s": measured_1,
                           "fps": {str(m): {str(f): v for f, v in e.items()} for m, e in est.items()}}
        # 5. a first run, analysis included, of a clip with two features
        if args.first_frames:
            e = d / "first"
            e.mkdir()
            subprocess.run([sys.executable, "-m", "mcflow", "synth", "crossing", "--frames", str(args.first_frames),
                            "--size", args.size, "--camera", "pan"], cwd=e, check=True, capture_output=True, env=ENV)
            shutil.copy(REPO / "graphs" / "streaks.yaml", e / "g.yaml")
            firsts = []
            for i, (name, extra) in enumerate([("serial (-j 1, streamed)", ["-j", "1"]),
                                               ("process x2", ["--executor", "process", "-j", "2"]),
                                               ("dask x2 (local cluster)", ["--executor", "dask", "-j", "2"])]):
                wall, rep = mcflow_run(e, f"cache{i}", "-o", f"write=out{i}.mp4", "--set",
                                       f"diagram.path=sections{i}.png", *extra)
                firsts.append({"executor": name, "wall_s": round(wall, 2),
                               **{f"{n}_s": round(rep["nodes"][n]["seconds"], 2)
                                  for n in ("camera", "track", "sections", "background", "occlusion")}})
            same = all((e / f"out{i}.mp4").read_bytes() == (e / "out0.mp4").read_bytes() for i in (1, 2))
            print(f"\n5. A first run of graphs/streaks.yaml, analysis included: `mcflow synth crossing` "
                  f"(two balls, panning camera), {args.first_frames} frames at {args.size}\n")
            print(f"{'executor':26s} {'wall s':>7s} {'camera':>7s} {'track':>7s} {'sections':>9s} "
                  f"{'background':>11s} {'occlusion':>10s}")
            for r in firsts:
                print(f"{r['executor']:26s} {r['wall_s']:7.2f} {r['camera_s']:7.2f} {r['track_s']:7.2f} "
                      f"{r['sections_s']:9.2f} {r['background_s']:11.2f} {r['occlusion_s']:10.2f}")
            print(f"outputs byte-identical to serial: {same}  (node seconds from --report: on Dask, nodes that "
                  f"ran side by side each count their own wall time)")
            result["first_run"] = {"frames": args.first_frames, "rows": firsts, "identical": same}
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"\nwrote {out}")


if __name__ == "__main__":
    main()
