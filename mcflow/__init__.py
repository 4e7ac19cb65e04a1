"""mcflow: cartoon-style motion cues for real video, as a graph of cached, content-hashed nodes."""

__version__ = "0.1.0"


def load_graph(path, overrides=()):
    """Read and validate a graph file against mcflow's ops (see :func:`mcflow.spec.load_graph`)."""
    from .nodes import all_ops
    from .spec import load_graph as _load

    return _load(path, overrides, ops=all_ops())


def run(graph, overrides=(), *, cache=None, executor=None, progress=False):
    """Run a graph (a path or a loaded :class:`~mcflow.engine.graph.Graph`); return the report."""
    from .engine.run import Runner
    from .engine.store import Store
    from .engine.graph import Graph

    g = graph if isinstance(graph, Graph) else load_graph(graph, overrides)
    return Runner(g, Store(cache), executor, progress=progress).run()


def node(*args, **kwargs):
    """Register an op (see :func:`mcflow.op.node`)."""
    from .op import node as _node

    return _node(*args, **kwargs)


__all__ = ["load_graph", "run", "node", "__version__"]
