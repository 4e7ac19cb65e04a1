"""Relative depth order of tracked features from their mutual occlusion (paper Sec. 3.2). Pure."""

from .picture import draw_graph
from .graph import break_cycles, depth_codes, depth_order, occlusion_graph, order_features
from .model import DepthOrder

__all__ = ["DepthOrder", "break_cycles", "depth_codes", "depth_order", "draw_graph", "occlusion_graph",
           "order_features"]
