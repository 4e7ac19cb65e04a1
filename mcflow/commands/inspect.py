"""``mcflow explain``, ``mcflow graph`` and ``mcflow ops``: what a graph would do, its DAG, the ops."""

from __future__ import annotations

from .common import UserError, load, open_store, place


def explain(args) -> int:
    from ..engine.explain import explain as verdicts_of
    from ..engine.run import Runner

    graph = load(args)
    verdicts = verdicts_of(Runner(graph, open_store(args)))
    dirty = [v for v in verdicts if v.status != "cached"]
    print(f"{graph.path.name}: {len(dirty)} of {len(verdicts)} nodes would recompute")
    for v in verdicts:
        print(v.line())
    return 0


def graph(args) -> int:
    from ..engine.run import Runner
    from ..graph_picture import as_text, write_picture

    g = load(args)
    print(as_text(g))
    if args.output:
        store = open_store(args)
        Runner(g, store).check_paths([], [place(args.output, "-o")])
        try:
            path = write_picture(g, args.output)
        except ValueError as e:
            raise UserError(str(e)) from None
        store.put_output(path, store.file_hash(path))
        print(f"wrote {path}")
    return 0


def ops(args) -> int:
    from ..nodes import all_ops
    from ..op import gives, takes, type_name

    for name, op in sorted(all_ops().items()):
        kind = " (per frame)" if op.per_frame else " (writes files)" if op.sink else ""
        print(f"{name}{kind}: {op.summary}")
        if op.inputs:
            print("    inputs: " + ", ".join(i.name + (f" ({takes(i).describe()})" if takes(i) else "")
                                          for i in op.inputs))
        if gives(op):
            print(f"    gives: {gives(op).describe()}")
        for p in op.params.values():
            d = "required" if p.required else f"default {p.default!r}"
            print(f"    {p.name}: {type_name(p.annotation)} ({d})")
        if op.style:
            print(f"    style sections: {', '.join(op.style)}")
    return 0
