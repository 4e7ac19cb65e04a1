"""Streak discs (paper Sec. 4.1): translucent discs drawn along a streak's path.

A streak line is a sequence of discs that grow smaller and more transparent
over time; the caller chooses centres, radii and colours, this module draws
them. Each disc is one instanced quad whose fragment shader computes an
analytic anti-aliased disc (coverage from the distance to the edge, a ~1 px
linear ramp centred on the radius). Output is premultiplied RGBA composited
in array order with the premultiplied "over" operator,
``dst = src + dst * (1 - src_alpha)``, i.e. ``glBlendFunc(ONE, ONE_MINUS_SRC_ALPHA)``.

Pixel convention (see ``shaders/lib/coords.glsl``): (x, y) pixels, origin
top-left, pixel (column j, row i) centred at (j, i).
"""

from __future__ import annotations

import moderngl
import numpy as np

from .context import check_gl_error, get_context, unbind_framebuffer
from .programs import load_program

_FLOATS_PER_DISC = 7  # cx, cy, radius, r, g, b, a
_MIN_CAPACITY = 256


def _as_inputs(centers, radii, colors) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    centers = np.asarray(centers, dtype=np.float32)
    radii = np.asarray(radii, dtype=np.float32)
    colors = np.asarray(colors, dtype=np.float32)
    if centers.ndim != 2 or centers.shape[1] != 2:
        raise ValueError(f"centers must have shape (N, 2), got {centers.shape}")
    n = centers.shape[0]
    if radii.shape != (n,):
        raise ValueError(f"radii must have shape ({n},) to match centers, got {radii.shape}")
    if colors.shape == (4,):
        colors = np.broadcast_to(colors, (n, 4))
    if colors.shape != (n, 4):
        raise ValueError(f"colors must have shape ({n}, 4) or (4,), got {colors.shape}")
    if not (np.isfinite(centers).all() and np.isfinite(radii).all() and np.isfinite(colors).all()):
        raise ValueError("centers, radii and colors must be finite (found NaN or inf)")
    return centers, radii, colors


class DiscRenderer:
    """Draws batches of anti-aliased translucent discs into a premultiplied RGBA layer.

    GL objects (framebuffer, instance buffer) live as long as the renderer and
    are reused between calls; call `release` or use it as a context manager.

    Parameters
    ----------
    width, height : int
        Layer size in pixels.
    samples : int, optional
        MSAA sample count; 0 (default) draws straight into a single-sampled
        buffer. The discs are anti-aliased analytically either way; samples
        only matter when other geometry shares the framebuffer.
    ctx : moderngl.Context, optional
        Defaults to the process context from `mcflow.render.context.get_context`.
    """

    def __init__(self, width: int, height: int, samples: int = 0, *, ctx: moderngl.Context | None = None):
        width, height, samples = int(width), int(height), int(samples)
        if width <= 0 or height <= 0:
            raise ValueError(f"layer size must be positive, got {width}x{height}")
        self.ctx = ctx if ctx is not None else get_context()
        if samples < 0 or samples > self.ctx.max_samples:
            raise ValueError(f"samples must be in 0..{self.ctx.max_samples} on this context, got {samples}")
        self.width, self.height, self.samples = width, height, samples
        self._program = load_program("disc", ctx=self.ctx)
        self._objects: list = []
        self._color = self._keep(self.ctx.renderbuffer((width, height), 4, samples=samples))
        self._fbo = self._keep(self.ctx.framebuffer(color_attachments=[self._color]))
        if samples:
            self._resolved_rb = self._keep(self.ctx.renderbuffer((width, height), 4))
            self._read_fbo = self._keep(self.ctx.framebuffer(color_attachments=[self._resolved_rb]))
        else:
            self._read_fbo = self._fbo
        self._vbo: moderngl.Buffer | None = None
        self._vao: moderngl.VertexArray | None = None
        self._capacity = 0
        self._staging = np.empty((0, _FLOATS_PER_DISC), dtype=np.float32)
        self._released = False
        check_gl_error("creating the disc renderer's framebuffer", self.ctx)

    def _keep(self, obj):
        self._objects.append(obj)
        return obj

    def _ensure_capacity(self, n: int) -> None:
        if n <= self._capacity:
            return
        capacity = max(_MIN_CAPACITY, 1 << (n - 1).bit_length())
        if self._vao is not None:
            self._vao.release()
        if self._vbo is not None:
            self._vbo.release()
        self._vbo = self.ctx.buffer(reserve=capacity * _FLOATS_PER_DISC * 4, dynamic=True)
        self._vao = self.ctx.vertex_array(
            self._program, [(self._vbo, "2f 1f 4f/i", "in_center", "in_radius", "in_color")]
        )
        self._staging = np.empty((capacity, _FLOATS_PER_DISC), dtype=np.float32)
        self._capacity = capacity

    def render(
        self,
        centers: np.ndarray,
        radii: np.ndarray,
        colors: np.ndarray,
        *,
        clear: bool = True,
        out: np.ndarray | None = None,
    ) -> np.ndarray:
        """Draw discs in array order and read the layer back.

        Parameters
        ----------
        centers : (N, 2) float32
            Disc centres, (x, y) pixels, origin top-left, pixel centres at integers.
        radii : (N,) float32
            Radii in pixels. Radii below 1.5 px are drawn at 1.5 px with alpha
            scaled by (r / 1.5)^2 (same ink, steady as it moves); radii <= 0 draw nothing.
        colors : (N, 4) or (4,) float32
            Straight (not premultiplied) RGBA in 0..1; values are clamped.
        clear : bool
            Clear the layer to transparent first (default); False draws over
            what earlier calls left.
        out : (H, W, 4) uint8, optional
            C-contiguous array to read into (avoids an allocation per frame).

        Returns
        -------
        (H, W, 4) uint8
            Premultiplied RGBA layer, row 0 = top of the image (``out`` if given).
        """
        if self._released:
            raise RuntimeError("DiscRenderer used after release()")
        centers, radii, colors = _as_inputs(centers, radii, colors)
        shape = (self.height, self.width, 4)
        if out is None:
            out = np.empty(shape, dtype=np.uint8)
        elif out.shape != shape or out.dtype != np.uint8 or not out.flags.c_contiguous:
            raise ValueError(f"out must be a C-contiguous uint8 array of shape {shape}, got {out.dtype} {out.shape}")
        ctx = self.ctx
        self._fbo.use()
        ctx.viewport = (0, 0, self.width, self.height)
        if clear:
            self._fbo.clear(0.0, 0.0, 0.0, 0.0)
        n = centers.shape[0]
        if n:
            self._ensure_capacity(n)
            staging = self._staging[:n]
            staging[:, 0:2] = centers
            staging[:, 2] = radii
            staging[:, 3:7] = colors
            self._vbo.write(staging)
            self._program["u_resolution"].value = (float(self.width), float(self.height))
            ctx.enable_only(moderngl.BLEND)
            # Premultiplied "over". moderngl.PREMULTIPLIED_ALPHA is (SRC_ALPHA, ONE): not this.
            ctx.blend_func = (moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA)
            ctx.blend_equation = moderngl.FUNC_ADD
            self._vao.render(moderngl.TRIANGLE_STRIP, vertices=4, instances=n)
        if self.samples:
            ctx.copy_framebuffer(self._read_fbo, self._fbo)
        self._read_fbo.read_into(out, components=4, dtype="f1", alignment=1)
        check_gl_error(f"drawing {n} discs", ctx)
        return out

    def release(self) -> None:
        """Free the GL objects; the renderer cannot be used afterwards. Safe to call twice."""
        if self._released:
            return
        unbind_framebuffer(self.ctx)
        for obj in (self._vao, self._vbo, *reversed(self._objects)):
            if obj is not None:
                obj.release()
        self._vao = self._vbo = None
        self._objects.clear()
        self._released = True

    def __enter__(self) -> DiscRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def render_discs(
    centers: np.ndarray,
    radii: np.ndarray,
    colors: np.ndarray,
    width: int,
    height: int,
    *,
    samples: int = 0,
) -> np.ndarray:
    """Draw discs into a fresh transparent ``(height, width, 4)`` uint8 premultiplied layer.

    One-shot form of `DiscRenderer.render` (same arguments and conventions);
    per-frame code should keep a `DiscRenderer` instead.
    """
    with DiscRenderer(width, height, samples=samples) as renderer:
        return renderer.render(centers, radii, colors)
