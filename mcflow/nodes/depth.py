"""Depth order from the occlusion graph (Sec. 3.2), with a picture of the graph (Fig. 3)."""

from __future__ import annotations

from typing import Any

from ..op import OutPath, node


@node()
def depth(track, *, picture: OutPath | None = None) -> Any:
    """Depth codes (0 = nearest) from the tracks' occlusion evidence, cycle edges removed; `picture` draws the graph."""
    from ..depth.graph import order_features
    from ..vision.tracks import TrackSet

    if not isinstance(track, TrackSet):
        raise ValueError("depth needs the output of a `track` node")
    order, graph = order_features(track.evidence, list(track.features))
    if picture:
        from ..atomic import write_image
        from ..depth.draw import draw_graph

        write_image(picture, draw_graph(graph, order.codes, list(order.removed)))
    return order
