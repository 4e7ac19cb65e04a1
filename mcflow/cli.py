"""The ``mcflow`` command line.  ``main(argv) -> exit code``; 2 means a user error."""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading

from . import __version__
from .commands.common import UserError

USER_ERROR = 2
# the scene kinds of `mcflow synth` (mcflow.synth.SCENE_KINDS, not imported: the CLI starts light)
SCENES = ("bounce", "pendulum", "crossing", "twins", "grow", "exit", "parts")


def _size(text: str) -> int:
    units = {"k": 1 << 10, "m": 1 << 20, "g": 1 << 30, "t": 1 << 40}
    t = text.strip().lower().removesuffix("b").removesuffix("i")
    try:
        n = float(t[:-1]) * units[t[-1]] if t and t[-1] in units else float(t)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a size: {text!r} (use e.g. 500M or 2G)") from None
    if not 0 < n < float(1 << 62):
        raise argparse.ArgumentTypeError(f"size {text!r}: give a size above 0 (e.g. 500M or 2G)")
    return int(n)


def _positive(kind, what: str, hi=None):
    def parse(text: str):
        try:
            v = kind(text)
        except (ValueError, argparse.ArgumentTypeError):
            raise argparse.ArgumentTypeError(f"not {what}: {text!r}") from None
        if not v > 0 or v != v or v == float("inf") or (hi is not None and v > hi):
            raise argparse.ArgumentTypeError(f"{text!r}: give {what} above 0" + (f" and at most {hi}" if hi else ""))
        return v
    return parse


def _seed(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if not 0 <= v < 2**31:
        raise argparse.ArgumentTypeError(f"seed {v}: give 0..{2**31 - 1}")
    return v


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
    r.add_argument("-o", "--output", metavar="[NODE=]OUT",
                   help="output path of the graph's writer node (NODE=OUT when it has several)")
    r.add_argument("--report", metavar="PATH", help="write a JSON report of what ran")
    r.add_argument("--executor", choices=("serial", "thread", "process", "dask"), default="serial",
                   help="how per-frame work runs (default serial); dask: on a local Dask cluster, or on the "
                        "one at --scheduler")
    r.add_argument("-j", "--jobs", type=_positive(int, "a whole number", 256), default=os.cpu_count() or 1,
                   help="workers for thread/process and the local Dask cluster (1..256); with serial or thread, "
                        "above 1 lets a streamed render run ahead in one helper process")
    r.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="with --executor dask: an existing cluster's scheduler (tcp://HOST:PORT; default "
                        "$MCFLOW_DASK_SCHEDULER, else a local cluster); the cache must be one every worker "
                        "reaches (a shared folder, or an fsspec URL with --cache)")
    r.add_argument("-q", "--quiet", action="store_true", help="no progress bars")
    r.add_argument("--preview", nargs="?", const="half", choices=("half", "full"), default=None,
                   help="a quick look: each video writer uses libx264 veryfast at half size (or full), and "
                        "writes NAME.preview.mp4 beside its final NAME.mp4 (a PNG folder: NAME-preview), "
                        "which is left alone")
    graph_cmd("explain", "say which nodes (and frames) would recompute and why, without running")
    g = graph_cmd("graph", "print the DAG; optionally draw it")
    g.add_argument("-o", "--output", metavar="FILE", help="write a picture (.svg or .png)")
    e = graph_cmd("export", "write a node's output as JSON (computing what is not cached)")
    e.add_argument("node", help="node name")
    e.add_argument("-o", "--output", metavar="FILE", required=True, help="JSON file to write ('-' for stdout)")
    c = command("clean", help="remove cache entries", description="Remove cache entries: everything by "
                       "default, or only old ones, or least recently used down to a size.")
    c.add_argument("--older-than", type=_positive(float, "a number of days"), metavar="DAYS",
                   help="remove entries unused for DAYS days (> 0)")
    c.add_argument("--max-size", type=_size, metavar="SIZE", help="shrink the cache to SIZE (e.g. 500M, 2G; > 0)")
    command("cache", help="show the cache's size and entry count", description="Show the cache's size "
                   "and entry count.")
    command("ops", help="list the ops and their params", description="List the ops and their params.")
    y = command("synth", help="write a synthetic clip with its outlines and ground truth",
                       description="Write a synthetic clip as video, with the frame-0 outlines as JSON (for "
                       "`track`) and the exact ground truth as JSON. Scenes: bounce, pendulum, crossing; and, hard "
                       "to track: twins (two identical balls that cross, among four objects), grow (a box growing "
                       "threefold as it turns), exit (a ball that leaves the frame and comes back), parts (a hand swinging "
                       "on a turning body, outlined as a part of it).")
    y.add_argument("scene", choices=SCENES)
    y.add_argument("-o", "--output", default="clip.mp4", help="video file, or a folder for PNG frames")
    y.add_argument("--outlines", default="outlines.json", help="outlines JSON to write")
    y.add_argument("--truth", default=None, help="ground-truth JSON to write (optional)")
    y.add_argument("--frames", type=_positive(int, "a whole number of frames", 100000), default=90)
    y.add_argument("--size", default="640x360", help="WIDTHxHEIGHT")
    y.add_argument("--camera", choices=("static", "pan", "panzoom"), default="static")
    y.add_argument("--lighting", type=float, default=0.0, help="lighting ramp amplitude (0.3 = 30 %%)")
    y.add_argument("--noise", type=float, default=0.0, help="sensor noise sigma, 8-bit levels")
    y.add_argument("--seed", type=_seed, default=0)
    y.add_argument("--post", action="store_true",
                   help="add a static post in front of the moving features (its place is in the truth JSON)")
    st = command("styles", help="list the style presets (and render a thumbnail of each)",
                 description="List the style presets in styles/ with what each does. --thumbnails DIR renders "
                             "each augmentation preset on the demo scene into DIR/NAME.png.")
    st.add_argument("--thumbnails", metavar="DIR", help="write a PNG thumbnail per preset into DIR")
    d = command("demo", help="run the shipped demo graph (writes demo.mp4)",
                       description="Run the shipped demo graph on a synthetic bouncing ball; writes demo.mp4.")
    d.add_argument("-o", "--output", metavar="OUT", help="output video (default demo.mp4)")
    d.add_argument("-q", "--quiet", action="store_true", help="no progress bars")
    return p


def _one_line(text: str) -> str:
    """A message as one line: control characters (a newline in a file name, say) written escaped."""
    return "".join(c if c.isprintable() or c == " " else repr(c)[1:-1] for c in text)


class Terminated(BaseException):
    """SIGTERM arrived: unwind like Ctrl-C (workers stopped, temporaries removed), exit 143."""


def _terminate(signum, frame):
    raise Terminated()


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if not args.command:
        _parser().print_help()
        return USER_ERROR
    from .engine.outputs import OutputError
    from .engine.run import RunError
    from .engine.store import NotACache
    from .spec import SpecError
    from .style import StyleError

    on_main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if on_main_thread else None
    try:
        return _dispatch(args)
    except (SpecError, RunError, StyleError, UserError, NotACache, OutputError) as e:
        if args.debug:
            raise
        print(f"mcflow: error: {_one_line(str(e))}", file=sys.stderr)
        return USER_ERROR
    except KeyboardInterrupt:
        print("mcflow: interrupted; everything finished so far is cached", file=sys.stderr)
        return 130
    except Terminated:
        print("mcflow: terminated; everything finished so far is cached", file=sys.stderr)
        return 143
    except Exception as e:  # an mcflow bug or a system problem: say so, briefly
        if args.debug:
            raise
        print(f"mcflow: internal error: {type(e).__name__}: {_one_line(str(e))} "
              f"(rerun with --debug for a traceback)", file=sys.stderr)
        return 1
    finally:
        if on_main_thread:
            signal.signal(signal.SIGTERM, previous)


def _dispatch(args) -> int:
    from .commands import COMMANDS

    cmd = args.command
    if cmd == "demo":
        args.graph, args.set, args.report = "demo", [], None
        args.executor, args.jobs, cmd = "serial", 1, "run"
    if cmd not in COMMANDS:
        raise UserError(f"unknown command {cmd}")
    module, name = COMMANDS[cmd]
    import importlib

    return getattr(importlib.import_module(f"mcflow.commands.{module}"), name)(args)
