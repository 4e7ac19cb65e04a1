"""``mcflow export GRAPH NODE``: a node's output as JSON (computing what is not cached)."""

from __future__ import annotations

import json

from .common import UserError, load, open_store, place, write_owned


def export(args) -> int:
    from ..engine.run import Runner
    from ..export import to_jsonable

    graph = load(args)
    if args.node not in graph.nodes:
        from ..spec import suggest

        raise UserError(f"{args.graph}: no node '{args.node}'{suggest(args.node, graph.nodes)}")
    store = open_store(args)
    runner = Runner(graph, store)
    runner.run([args.node], also_writes=[] if args.output == "-" else [place(args.output, "export -o")])
    try:
        text = json.dumps(to_jsonable(runner.value(args.node)), indent=1, allow_nan=False)
    except (TypeError, ValueError) as e:
        raise UserError(f"node '{args.node}' ({graph.nodes[args.node].op}) has no JSON form: {e}") from None
    if args.output == "-":
        print(text)
    else:
        write_owned(store, args.output, text + "\n")
    return 0
