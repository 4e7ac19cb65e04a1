"""Headless OpenGL rendering of motion cues into premultiplied RGBA layers, and compositing.

Only this package imports moderngl. `context.get_context` makes the process's one
GL context (EGL, or OSMesa where EGL is missing; ``MCFLOW_GL_BACKEND`` forces one).
`CueLayer` draws streak discs and ghost lines into one layer.
"""

from .composite import over, over_layers, premultiply
from .context import GLError, GLUnavailable, backend, get_context
from .discs import DiscRenderer, render_discs
from .layer import CueLayer, render_lines
from .programs import ShaderError, load_program, program_files

__all__ = [
    "CueLayer",
    "DiscRenderer",
    "GLError",
    "GLUnavailable",
    "ShaderError",
    "backend",
    "get_context",
    "load_program",
    "over",
    "over_layers",
    "premultiply",
    "program_files",
    "render_discs",
    "render_lines",
]
