"""``mcflow run GRAPH`` (and ``mcflow demo``): run a graph, reusing everything cached."""

from __future__ import annotations

import json
import sys

from .common import UserError, graph_path, load, open_store, place, write_owned


def output_set(graph_file, out: str | None) -> list[str]:
    """``-o OUT`` becomes ``--set WRITER.path=OUT`` for the graph's one writer node; with several
    writers it must name one (``-o NODE=OUT``)."""
    if not out:
        return []
    from .. import load_graph

    graph = load_graph(graph_file)
    sinks = graph.writers()
    node, sep, path = out.partition("=")
    if sep and node in graph.nodes:
        if node not in sinks:
            raise UserError(f"-o {out}: node '{node}' writes no file; writers: {', '.join(sinks) or 'none'}")
        return [f"{node}.path={json.dumps(path)}"]
    if len(sinks) != 1:
        raise UserError(f"{graph_file}: -o needs NODE=PATH here: the graph has "
                        f"{len(sinks) or 'no'} writer nodes{': ' + ', '.join(sinks) if sinks else ''}")
    return [f"{sinks[0]}.path={json.dumps(out)}"]


def preview_sets(graph, size: str) -> list[str]:
    """``--preview``: each ``write_video`` node writes ``NAME.preview.EXT`` beside its ``NAME.EXT`` (a
    PNG folder ``NAME-preview``: a dot would read as a video suffix), with libx264's veryfast preset,
    at half size unless ``size`` is ``"full"``. Only the writers' params change: everything upstream
    stays cached."""
    from pathlib import Path

    sets = []
    for name in graph.writers():
        spec = graph.nodes[name]
        if spec.op != "write_video":
            continue
        p = Path(str(spec.params.get("path", graph.op(name).params["path"].default)))
        new = p.with_name(f"{p.stem}.preview{p.suffix}") if p.suffix else p.with_name(f"{p.name}-preview")
        sets += [f"{name}.path={json.dumps(str(new))}", f"{name}.preset=veryfast",
                 f"{name}.scale={0.5 if size == 'half' else 1.0}"]
    return sets


def run(args) -> int:
    from ..engine.executors import make_executor
    from ..engine.run import Runner

    sets = output_set(graph_path(args.graph), getattr(args, "output", None))
    graph = load(args, sets)
    if getattr(args, "preview", None):
        graph = load(args, sets + preview_sets(graph, args.preview))
    store = open_store(args)
    also = [place(args.report, "--report")] if args.report else []
    scheduler = getattr(args, "scheduler", None)
    if scheduler and args.executor != "dask":
        raise UserError(f"--scheduler {scheduler} is for --executor dask")
    if args.executor in ("process", "dask") and str(store.root).startswith("memory://"):
        raise UserError(f"--cache {store.root} lives in this process's memory: --executor {args.executor} "
                        f"runs work in other processes; use a folder or a file:// URL")
    try:
        executor = make_executor(args.executor, args.jobs, scheduler)
    except ValueError as e:   # no scheduler at that address, dask missing
        raise UserError(str(e)) from None
    try:
        if hasattr(executor, "check_store"):   # a cluster: every worker must reach the cache
            store.claim()
            try:
                executor.check_store(str(store.root))
            except ValueError as e:
                raise UserError(str(e)) from None
        helpers = 1 if executor.shares_process and args.jobs > 1 else 0   # a second core for streamed renders
        report = Runner(graph, store, executor, progress=not args.quiet and sys.stderr.isatty(),
                        helpers=helpers).run(also_writes=also)
    except BaseException:
        executor.close(cancel=True)   # Ctrl-C, SIGTERM, an error: stop the workers now
        raise
    executor.close()
    if args.report:
        write_owned(store, args.report, json.dumps(report.to_json(), indent=2) + "\n")
    done = report.computed()
    total = sum(r.seconds for r in report.nodes.values())
    print(f"{graph.path.name}: {len(done)} of {len(report.nodes)} nodes computed"
          + (f" ({', '.join(done)})" if done else ", all cached") + f" in {total:.2f} s", file=sys.stderr)
    return 0
