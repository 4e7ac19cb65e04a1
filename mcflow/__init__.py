"""mcflow: cartoon-style motion cues for real video, as a graph of cached, content-hashed nodes."""

__version__ = "0.1.0"


def load_graph(path, overrides=()):
    """Read and validate a graph file (see :func:`mcflow.spec.load_graph`)."""
    from .spec import load_graph as _load

    return _load(path, overrides)


def run(graph, overrides=(), *, cache=None, executor=None, progress=False):
    """Run a graph (a path or a loaded :class:`~mcflow.spec.Graph`); return the report."""
    from .engine.run import Runner
    from .engine.store import Store
    from .spec import Graph

    g = graph if isinstance(graph, Graph) else load_graph(graph, overrides)
    return Runner(g, Store(cache), executor, progress=progress).run()


def node(*args, **kwargs):
    """Register an op (see :func:`mcflow.engine.node.node`)."""
    from .engine.node import node as _node

    return _node(*args, **kwargs)


__all__ = ["load_graph", "run", "node", "__version__"]
