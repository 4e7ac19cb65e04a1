"""Depth order from the occlusion graph (Sec. 3.2), with a picture of the graph (Fig. 3)."""

from __future__ import annotations

from typing import Any

from ..op import OutPath, node


@node()
def depth(track, *, picture: OutPath | None = None) -> Any:
    """Depth codes (0 = nearest), the weighted occlusion graph, the cycle edges removed; `picture` draws it."""
    from ..depth.graph import depth_order
    from ..vision.tracks import TrackSet

    if not isinstance(track, TrackSet):
        raise ValueError("depth needs the output of a `track` node")
    evidence = {(a, b): n for a, b, n in track.evidence}
    codes, graph, removed = depth_order(evidence, list(track.features))
    edges = sorted((a, b, int(d["weight"])) for a, b, d in graph.edges(data=True))
    if picture:

        from ..atomic import write_image
        from ..depth.draw import draw_graph

        img = draw_graph(graph, codes, removed)
        write_image(picture, img)
    return {"depth": codes, "edges": [list(e) for e in edges],
            "removed": [[a, b, int(w)] for a, b, w in removed]}
