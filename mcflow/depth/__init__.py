"""Relative depth order of tracked features from their mutual occlusion (paper Sec. 3.2). Pure."""

from .draw import draw_graph
from .graph import break_cycles, depth_codes, depth_order, occlusion_graph

__all__ = ["break_cycles", "depth_codes", "depth_order", "draw_graph", "occlusion_graph"]
