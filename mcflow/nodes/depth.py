"""Depth order from the occlusion graph (Sec. 3.2), with a picture of the graph (Fig. 3)."""

from __future__ import annotations


from ..op import OutPath, node
from .kinds import DepthCodes, Tracks


@node()
def depth(track: Tracks, *, picture: OutPath | None = None) -> DepthCodes:
    """Depth codes (0 = nearest) from the tracks' occlusion evidence, cycle edges removed; `picture` draws the graph."""
    from ..depth.graph import order_features
    order, graph = order_features(track.evidence, list(track.features))
    if picture:
        from ..atomic import write_image
        from ..depth.picture import draw_graph

        write_image(picture, draw_graph(graph, order.codes, list(order.removed)))
    return order
