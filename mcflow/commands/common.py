"""What every command shares: the user-error type, finding a graph file, the cache, and the files a
command writes itself."""

from __future__ import annotations

from pathlib import Path


class UserError(Exception):
    pass


def graph_path(arg: str) -> Path:
    """A graph file; a bare name like ``demo`` also finds the graphs shipped with mcflow."""
    p = Path(arg)
    if p.exists() or p.suffix:
        return p
    from ..resources import data_dir

    shipped = data_dir("graphs") / f"{arg}.yaml"
    return shipped if shipped.exists() else p


def open_store(args):
    from ..engine.store import Store

    try:
        return Store(args.cache) if args.cache else Store()
    except ValueError as e:   # a URL fsspec cannot open, or one that cannot write a file whole
        raise UserError(str(e)) from None


def load(args, extra_sets: list[str] | None = None):
    from .. import load_graph

    return load_graph(graph_path(args.graph), list(args.set) + (extra_sets or []))


def place(path: str, who: str, folder: bool | None = False):
    """A path the command itself writes (a report, an export, outlines: files), for the output checks."""
    from ..engine.outputs import Place

    return Place(Path(path).absolute(), who, folder=folder)


def write_owned(store, path: str, text: str) -> None:
    """Write a file the CLI makes (report, export, outlines) atomically, and record it as mcflow's."""
    from ..atomic import write_text

    try:
        write_text(path, text)
    except OSError as e:
        raise UserError(f"cannot write {path}: {e.strerror or e}") from None
    store.put_output(path, store.file_hash(path))
