"""Relative depth order from the occlusion graph (paper Sec. 3.2).

Nodes are the tracked features; an edge ``i -> j`` says feature i was seen occluding feature j,
weighted by how many times. Cycles (noise, or a violated assumption) are broken by removing the
least-weight edge of a cycle; then every unoccluded node (no incoming edge) gets depth code 0 and
every other node the hop count of the longest path reaching it from an unoccluded node. Smaller
codes are nearer the camera. Disconnected groups get no common order.
"""

from __future__ import annotations

from collections.abc import Iterable

import networkx as nx


def occlusion_graph(evidence: dict[tuple[str, str], int], features: Iterable[str]) -> nx.DiGraph:
    """The weighted occlusion graph.

    Parameters
    ----------
    evidence : {(occluder, occluded): count}; counts <= 0 and self-pairs are ignored.
    features : every tracked feature (each becomes a node, with or without edges).

    Returns
    -------
    nx.DiGraph with edge ``i -> j`` (i occludes j) carrying ``weight`` = count.

    Raises
    ------
    ValueError
        When the evidence names a feature not in ``features``.
    """
    g = nx.DiGraph()
    g.add_nodes_from(features)
    for (i, j), w in sorted(evidence.items(), key=lambda kv: (str(kv[0][0]), str(kv[0][1]))):
        for n in (i, j):
            if n not in g:
                raise ValueError(f"occlusion evidence names feature {n!r}, which is not among the tracked "
                                 f"features {sorted(map(str, g.nodes))}")
        if i != j and w > 0:
            g.add_edge(i, j, weight=int(w))
    return g


def _edge_key(g: nx.DiGraph, e: tuple) -> tuple:
    return g.edges[e]["weight"], str(e[0]), str(e[1])


def break_cycles(g: nx.DiGraph) -> tuple[nx.DiGraph, list[tuple[str, str, int]]]:
    """Remove least-weight cycle edges until the graph is acyclic.

    Every edge inside a strongly connected component lies on a cycle, and the lightest edge of
    a component is the lightest edge of each cycle through it; removing it (ties broken by the
    occluder's, then the occluded's name) and repeating gives a result that depends only on the
    graph, never on node or edge insertion order.

    Parameters
    ----------
    g : weighted occlusion graph (not modified).

    Returns
    -------
    (acyclic copy of ``g``, removed edges as ``(occluder, occluded, weight)`` in removal order)
    """
    h = g.copy()
    removed: list[tuple[str, str, int]] = []
    for u in [u for u in h.nodes if h.has_edge(u, u)]:
        removed.append((u, u, int(h.edges[u, u].get("weight", 1))))
        h.remove_edge(u, u)
    for u, v in h.edges:
        h.edges[u, v].setdefault("weight", 1)
    while True:
        comps = [c for c in nx.strongly_connected_components(h) if len(c) > 1]
        if not comps:
            return h, removed
        candidates = [e for c in comps for e in h.subgraph(c).edges]
        u, v = min(candidates, key=lambda e: _edge_key(h, e))
        removed.append((u, v, int(h.edges[u, v]["weight"])))
        h.remove_edge(u, v)


def depth_codes(g: nx.DiGraph) -> dict[str, int]:
    """Depth code per node of an acyclic occlusion graph.

    Unoccluded nodes (no incoming edge) get 0; every other node the maximum hop count over
    paths from any unoccluded node to it (its longest-path depth). Smaller = nearer the camera.

    Raises
    ------
    ValueError
        When ``g`` has a cycle (run :func:`break_cycles` first).
    """
    if not nx.is_directed_acyclic_graph(g):
        raise ValueError("the occlusion graph has a cycle; break it with break_cycles() first")
    codes: dict = {}
    for n in nx.lexicographical_topological_sort(g, key=str):
        codes[n] = max((codes[p] + 1 for p in g.predecessors(n)), default=0)
    return {n: codes[n] for n in g.nodes}


def depth_order(evidence: dict[tuple[str, str], int],
                features: Iterable[str]) -> tuple[dict[str, int], nx.DiGraph, list[tuple[str, str, int]]]:
    """Occlusion evidence -> depth codes: :func:`occlusion_graph`, :func:`break_cycles`,
    :func:`depth_codes`.

    Returns
    -------
    (codes, the acyclic graph the codes come from, the removed cycle edges)
    """
    g, removed = break_cycles(occlusion_graph(evidence, features))
    return depth_codes(g), g, removed


def order_features(evidence, features: Iterable[str]):
    """The ``depth`` node's work: occlusion evidence ``(occluder, occluded, count)`` triples (or a
    ``{(occluder, occluded): count}`` mapping) -> a :class:`mcflow.depth.model.DepthOrder`, with the
    acyclic graph for drawing it.

    Returns
    -------
    (DepthOrder, nx.DiGraph)
    """
    from .model import DepthOrder

    ev = dict(evidence) if isinstance(evidence, dict) else {(a, b): int(n) for a, b, n in evidence}
    codes, g, removed = depth_order(ev, list(features))
    edges = tuple(sorted((a, b, int(d["weight"])) for a, b, d in g.edges(data=True)))
    return DepthOrder(codes={k: int(v) for k, v in codes.items()}, edges=edges,
                      removed=tuple((a, b, int(w)) for a, b, w in removed)), g
