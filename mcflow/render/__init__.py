"""Headless OpenGL rendering of motion cues into premultiplied RGBA layers, and compositing.

Only this package imports moderngl. `context.get_context` makes the process's one
GL context (EGL, or OSMesa where EGL is missing; ``MCFLOW_GL_BACKEND`` forces one).
`CueLayer` draws streak discs and ghost lines into one layer.
"""

import importlib

# Names and the submodule each comes from, imported on first use: planning a run reads only
# `programs.program_files`, without numpy or a GL library.
_FROM = {"over": "composite", "over_layers": "composite", "premultiply": "composite",
         "GLError": "context", "GLUnavailable": "context", "backend": "context", "get_context": "context",
         "DiscRenderer": "discs", "render_discs": "discs", "CueLayer": "layer", "render_lines": "layer",
         "ShaderError": "programs", "load_program": "programs", "program_files": "programs"}


def __getattr__(name: str):
    if name in _FROM:
        return getattr(importlib.import_module(f"{__name__}.{_FROM[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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
