"""The ``mcflow`` command line.  ``main(argv) -> exit code``; 2 means a user error."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from . import __version__

USER_ERROR = 2


class UserError(Exception):
    pass


def _graph_path(arg: str) -> Path:
    """A graph file; a bare name like ``demo`` also finds the graphs shipped with mcflow."""
    p = Path(arg)
    if p.exists() or p.suffix:
        return p
    from .resources import data_dir

    shipped = data_dir("graphs") / f"{arg}.yaml"
    return shipped if shipped.exists() else p


def _size(text: str) -> int:
    units = {"k": 1 << 10, "m": 1 << 20, "g": 1 << 30, "t": 1 << 40}
    t = text.strip().lower().removesuffix("b").removesuffix("i")
    try:
        if t and t[-1] in units:
            return int(float(t[:-1]) * units[t[-1]])
        return int(t)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a size: {text!r} (use e.g. 500M or 2G)") from None


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="mcflow", description="Cartoon-style motion cues for real video: run YAML "
                                "graphs of cached, content-hashed nodes.")
    p.add_argument("--version", action="version", version=f"mcflow {__version__}")
    p.add_argument("--debug", action="store_true", help="show tracebacks")
    p.add_argument("--cache", metavar="DIR", help="cache folder (default $MCFLOW_CACHE or ./.mcflow)")
    # the same two options after the command too (`mcflow run g.yaml --cache DIR`)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks")
    common.add_argument("--cache", metavar="DIR", default=argparse.SUPPRESS,
                        help="cache folder (default $MCFLOW_CACHE or ./.mcflow)")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    def command(name: str, **kw) -> argparse.ArgumentParser:
        return sub.add_parser(name, parents=[common], **kw)

    def graph_cmd(name: str, help: str) -> argparse.ArgumentParser:
        c = command(name, help=help, description=help)
        c.add_argument("graph", help="graph YAML file (or the name of a shipped graph, e.g. demo)")
        c.add_argument("--set", action="append", default=[], metavar="NODE.PARAM=VALUE",
                       help="override a param (NODE.PARAM=VALUE, style.SECTION.PARAM=VALUE or style=PRESET; VALUE is YAML)")
        return c

    r = graph_cmd("run", "run a graph, reusing everything cached")
    r.add_argument("-o", "--output", metavar="OUT", help="output path of the graph's writer node")
    r.add_argument("--report", metavar="PATH", help="write a JSON report of what ran")
    r.add_argument("--executor", choices=("serial", "thread", "process"), default="serial",
                   help="how per-frame work runs (default serial)")
    r.add_argument("-j", "--jobs", type=int, default=os.cpu_count() or 1, help="workers for thread/process")
    r.add_argument("-q", "--quiet", action="store_true", help="no progress bars")
    graph_cmd("explain", "say which nodes (and frames) would recompute and why, without running")
    g = graph_cmd("graph", "print the DAG; optionally draw it")
    g.add_argument("-o", "--output", metavar="FILE", help="write a picture (.svg or .png)")
    e = graph_cmd("export", "write a node's output as JSON (computing what is not cached)")
    e.add_argument("node", help="node name")
    e.add_argument("-o", "--output", metavar="FILE", required=True, help="JSON file to write ('-' for stdout)")
    c = command("clean", help="remove cache entries", description="Remove cache entries: everything by "
                       "default, or only old ones, or least recently used down to a size.")
    c.add_argument("--older-than", type=float, metavar="DAYS", help="remove entries unused for DAYS days")
    c.add_argument("--max-size", type=_size, metavar="SIZE", help="shrink the cache to SIZE (e.g. 500M, 2G)")
    command("cache", help="show the cache's size and entry count", description="Show the cache's size "
                   "and entry count.")
    command("ops", help="list the ops and their params", description="List the ops and their params.")
    y = command("synth", help="write a synthetic clip with its outlines and ground truth",
                       description="Write a synthetic clip (bounce, pendulum, crossing) as video, with the frame-0 "
                       "outlines as JSON (for `track`) and the exact ground truth as JSON.")
    y.add_argument("scene", choices=("bounce", "pendulum", "crossing"))
    y.add_argument("-o", "--output", default="clip.mp4", help="video file, or a folder for PNG frames")
    y.add_argument("--outlines", default="outlines.json", help="outlines JSON to write")
    y.add_argument("--truth", default=None, help="ground-truth JSON to write (optional)")
    y.add_argument("--frames", type=int, default=90)
    y.add_argument("--size", default="640x360", help="WIDTHxHEIGHT")
    y.add_argument("--camera", choices=("static", "pan", "panzoom"), default="static")
    y.add_argument("--lighting", type=float, default=0.0, help="lighting ramp amplitude (0.3 = 30 %%)")
    y.add_argument("--noise", type=float, default=0.0, help="sensor noise sigma, 8-bit levels")
    y.add_argument("--seed", type=int, default=0)
    st = command("styles", help="list the style presets (and render a thumbnail of each)",
                 description="List the style presets in styles/ with what each does. --thumbnails DIR renders "
                             "each augmentation preset on the demo scene into DIR/NAME.png.")
    st.add_argument("--thumbnails", metavar="DIR", help="write a PNG thumbnail per preset into DIR")
    d = command("demo", help="run the shipped demo graph (writes demo.mp4)",
                       description="Run the shipped demo graph on a synthetic bouncing ball; writes demo.mp4.")
    d.add_argument("-o", "--output", metavar="OUT", help="output video (default demo.mp4)")
    d.add_argument("-q", "--quiet", action="store_true", help="no progress bars")
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if not args.command:
        _parser().print_help()
        return USER_ERROR
    from .engine.run import RunError
    from .spec import SpecError
    from .style import StyleError

    try:
        return _dispatch(args)
    except (SpecError, RunError, StyleError, UserError) as e:
        if args.debug:
            raise
        print(f"mcflow: error: {e}", file=sys.stderr)
        return USER_ERROR
    except KeyboardInterrupt:
        print("mcflow: interrupted; everything finished so far is cached", file=sys.stderr)
        return 130
    except Exception as e:  # an mcflow bug or a system problem: say so, briefly
        if args.debug:
            raise
        print(f"mcflow: internal error: {type(e).__name__}: {e} (rerun with --debug for a traceback)",
              file=sys.stderr)
        return 1


def _store(args):
    from .engine.store import Store

    return Store(args.cache) if args.cache else Store()


def _load(args, extra_sets: list[str] | None = None):
    from .spec import load_graph

    return load_graph(_graph_path(args.graph), list(args.set) + (extra_sets or []))


def _output_set(graph_path: Path, out: str | None) -> list[str]:
    """``-o OUT`` becomes ``--set WRITER.path=OUT`` for the graph's writer node."""
    if not out:
        return []
    from .spec import load_graph

    graph = load_graph(graph_path)
    sinks = [n for n in graph.order if graph.op(n).sink]
    pick = "write" if "write" in sinks else sinks[0] if len(sinks) == 1 else None
    if pick is None:
        raise UserError(f"{graph_path}: -o needs exactly one writer node (or one named 'write'); "
                        f"found {', '.join(sinks) or 'none'}; use --set NODE.path=... instead")
    return [f"{pick}.path={json.dumps(str(out))}"]


def _dispatch(args) -> int:  # noqa: C901 - a flat command switch
    cmd = args.command
    if cmd == "demo":
        args.graph, args.set, args.report = "demo", [], None
        args.executor, args.jobs, cmd = "serial", 1, "run"
    if cmd == "run":
        return _run(args)
    if cmd == "explain":
        from .engine.explain import explain
        from .engine.run import Runner

        graph = _load(args)
        verdicts = explain(Runner(graph, _store(args)))
        dirty = [v for v in verdicts if v.status != "cached"]
        print(f"{graph.path.name}: {len(dirty)} of {len(verdicts)} nodes would recompute")
        for v in verdicts:
            print(v.line())
        return 0
    if cmd == "graph":
        from .engine.draw import as_text, write_picture

        graph = _load(args)
        print(as_text(graph))
        if args.output:
            try:
                print(f"wrote {write_picture(graph, args.output)}")
            except ValueError as e:
                raise UserError(str(e)) from None
        return 0
    if cmd == "export":
        return _export(args)
    if cmd == "clean":
        res = _store(args).clean(older_than_days=args.older_than, max_bytes=args.max_size)
        print(f"removed {res['removed_records']} entries, {res['removed_bytes'] / 1e6:.1f} MB")
        return 0
    if cmd == "cache":
        st = _store(args).stats()
        print(f"{st['root']}: {st['records']} entries, {st['blobs']} blobs, {st['bytes'] / 1e6:.1f} MB")
        return 0
    if cmd == "synth":
        return _synth(args)
    if cmd == "styles":
        from . import stylesheet
        from .presets import preset_names

        names = preset_names()
        width = max(len(n) for n in names)
        for n in names:
            print(f"{n:<{width}}  {stylesheet.describe(n)}")
        if args.thumbnails:
            for path in stylesheet.thumbnails(args.thumbnails, store=_store(args), quiet=False):
                print(f"wrote {path}")
        return 0
    if cmd == "ops":
        from .engine.node import load_ops
        from .engine.types import type_name

        for name, op in sorted(load_ops().items()):
            kind = " (per frame)" if op.per_frame else " (writes files)" if op.sink else ""
            print(f"{name}{kind}: {op.summary}")
            if op.inputs:
                print(f"    inputs: {', '.join(i.name for i in op.inputs)}")
            for p in op.params.values():
                d = "required" if p.required else f"default {p.default!r}"
                print(f"    {p.name}: {type_name(p.annotation)} ({d})")
            if op.style:
                print(f"    style sections: {', '.join(op.style)}")
        return 0
    raise UserError(f"unknown command {cmd}")


def _run(args) -> int:
    from .engine.executors import make_executor
    from .engine.run import Runner

    sets = _output_set(_graph_path(args.graph), getattr(args, "output", None))
    graph = _load(args, sets)
    executor = make_executor(args.executor, args.jobs)
    try:
        report = Runner(graph, _store(args), executor, progress=not args.quiet and sys.stderr.isatty()).run()
    finally:
        executor.close()
    if args.report:
        Path(args.report).write_text(json.dumps(report.to_json(), indent=2) + "\n", encoding="utf-8")
    done = report.computed()
    total = sum(r.seconds for r in report.nodes.values())
    print(f"{graph.path.name}: {len(done)} of {len(report.nodes)} nodes computed"
          + (f" ({', '.join(done)})" if done else ", all cached") + f" in {total:.2f} s", file=sys.stderr)
    return 0


def _export(args) -> int:
    from .engine.run import Runner
    from .export import to_jsonable

    graph = _load(args)
    if args.node not in graph.nodes:
        from .spec import _suggest

        raise UserError(f"{args.graph}: no node '{args.node}'{_suggest(args.node, graph.nodes)}")
    runner = Runner(graph, _store(args))
    runner.run([args.node])
    text = json.dumps(to_jsonable(runner.value(args.node)), indent=1, allow_nan=False)
    if args.output == "-":
        print(text)
    else:
        Path(args.output).write_text(text + "\n", encoding="utf-8")
    return 0


def _synth(args) -> int:
    from fractions import Fraction

    from .export import to_jsonable
    from .io import VideoInfo, write_video
    from .synth import make_scene

    try:
        w, h = (int(x) for x in args.size.lower().split("x"))
    except ValueError:
        raise UserError(f"--size {args.size!r}: expected WIDTHxHEIGHT, e.g. 640x360") from None
    try:
        scene = make_scene(args.scene, width=w, height=h, frames=args.frames, seed=args.seed, camera=args.camera,
                           lighting=args.lighting, noise=args.noise)
    except ValueError as e:
        raise UserError(str(e)) from None
    fps = Fraction(scene.fps).limit_denominator(1001)
    info = VideoInfo(width=w, height=h, frames=len(scene), fps=fps, time_base=1 / fps)
    n = write_video(args.output, (scene.frame(t) for t in range(len(scene))), info)
    feats = ",\n".join(f'    {json.dumps(k)}: {json.dumps(np_round(v))}' for k, v in scene.outlines.items())
    Path(args.outlines).write_text(f'{{"frame": 0, "features": {{\n{feats}\n}}}}\n', encoding="utf-8")
    if args.truth:
        Path(args.truth).write_text(json.dumps(to_jsonable(scene.truth), indent=1) + "\n", encoding="utf-8")
    print(f"wrote {args.output} ({n} frames, {w}x{h}), {args.outlines}" + (f", {args.truth}" if args.truth else ""))
    return 0


def np_round(points, digits: int = 2) -> list:
    """An (N, 2) array as a list of [x, y] rounded to ``digits`` decimals."""
    return [[round(float(x), digits), round(float(y), digits)] for x, y in points]
