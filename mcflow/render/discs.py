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

from typing import Self

import moderngl
import numpy as np

from .context import check_gl_error, get_context, unbind_framebuffer
from .programs import load_program

_FLOATS_PER_DISC = 7  # cx, cy, radius, r, g, b, a
_MIN_CAPACITY = 256


def as_inputs(centers, radii, colors) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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


class Target:
    """A premultiplied RGBA framebuffer (optionally multisampled) that instanced batches draw into."""

    def __init__(self, ctx: moderngl.Context, width: int, height: int, samples: int, owner: str):
        width, height, samples = int(width), int(height), int(samples)
        if width <= 0 or height <= 0:
            raise ValueError(f"layer size must be positive, got {width}x{height}")
        if samples < 0 or samples > ctx.max_samples:
            raise ValueError(f"samples must be in 0..{ctx.max_samples} on this context, got {samples}")
        self.ctx, self.width, self.height, self.samples = ctx, width, height, samples
        self.shape = (height, width, 4)
        self._objects: list = []
        color = self._keep(ctx.renderbuffer((width, height), 4, samples=samples))
        self.fbo = self._keep(ctx.framebuffer(color_attachments=[color]))
        if samples:
            resolved = self._keep(ctx.renderbuffer((width, height), 4))
            self._read_fbo = self._keep(ctx.framebuffer(color_attachments=[resolved]))
        else:
            self._read_fbo = self.fbo
        # A new renderbuffer's contents are undefined: start transparent.
        self.clear()
        check_gl_error(f"creating the {owner}'s framebuffer", ctx)

    def _keep(self, obj):
        self._objects.append(obj)
        return obj

    def use(self, blend: str = "over") -> None:
        """Bind the framebuffer and set the state every batch draws with: premultiplied "over", or
        ``"max"`` (per channel maximum: a translucent brush swept over a path leaves its own opacity,
        however often it passes, instead of compounding)."""
        ctx = self.ctx
        self.fbo.use()
        ctx.viewport = (0, 0, self.width, self.height)
        ctx.enable_only(moderngl.BLEND)
        # Premultiplied "over". moderngl.PREMULTIPLIED_ALPHA is (SRC_ALPHA, ONE): not this.
        ctx.blend_func = (moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA)
        ctx.blend_equation = moderngl.MAX if blend == "max" else moderngl.FUNC_ADD

    def clear(self) -> None:
        self.fbo.use()
        self.fbo.clear(0.0, 0.0, 0.0, 0.0)

    def check_out(self, out: np.ndarray | None) -> np.ndarray:
        if out is None:
            return np.empty(self.shape, dtype=np.uint8)
        if out.shape != self.shape or out.dtype != np.uint8 or not out.flags.c_contiguous:
            raise ValueError(
                f"out must be a C-contiguous uint8 array of shape {self.shape}, got {out.dtype} {out.shape}"
            )
        return out

    def read(self, out: np.ndarray) -> np.ndarray:
        if self.samples:
            self.ctx.copy_framebuffer(self._read_fbo, self.fbo)
        self._read_fbo.read_into(out, components=4, dtype="f1", alignment=1)
        return out

    def read_box(self, x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
        """Pixels ``[y0:y1, x0:x1]`` only (rows counted from the top, as :meth:`read` gives them)."""
        if self.samples:
            self.ctx.copy_framebuffer(self._read_fbo, self.fbo)
        out = np.empty((y1 - y0, x1 - x0, 4), np.uint8)
        self._read_fbo.read_into(out, viewport=(x0, y0, x1 - x0, y1 - y0), components=4, dtype="f1", alignment=1)
        return out

    def release(self) -> None:
        unbind_framebuffer(self.ctx)
        for obj in reversed(self._objects):
            obj.release()
        self._objects.clear()


class InstanceStream:
    """One instanced quad per row of a float32 staging array; the buffer grows by powers of two.

    ``layout`` is a moderngl buffer format with per-instance ``/i`` and ``names`` its attributes.
    """

    def __init__(self, ctx: moderngl.Context, program: moderngl.Program, floats: int, layout: str, names):
        self.ctx, self.program, self.floats = ctx, program, floats
        self._layout, self._names = layout, tuple(names)
        self._vbo: moderngl.Buffer | None = None
        self._vao: moderngl.VertexArray | None = None
        self._capacity = 0
        self._staging = np.empty((0, floats), dtype=np.float32)

    def staging(self, n: int) -> np.ndarray:
        """Return an (n, floats) float32 view to fill, growing the GL buffer if needed."""
        if n > self._capacity:
            capacity = max(_MIN_CAPACITY, 1 << (n - 1).bit_length())
            self._free()
            self._vbo = self.ctx.buffer(reserve=capacity * self.floats * 4, dynamic=True)
            self._vao = self.ctx.vertex_array(self.program, [(self._vbo, self._layout, *self._names)])
            self._staging = np.empty((capacity, self.floats), dtype=np.float32)
            self._capacity = capacity
        return self._staging[:n]

    def draw(self, n: int, resolution: tuple[int, int]) -> None:
        """Upload the first ``n`` staged rows and draw them into the bound target, in row order."""
        if n == 0:
            return
        self._vbo.write(self._staging[:n])
        self.program["u_resolution"].value = (float(resolution[0]), float(resolution[1]))
        self._vao.render(moderngl.TRIANGLE_STRIP, vertices=4, instances=n)

    def _free(self) -> None:
        for obj in (self._vao, self._vbo):
            if obj is not None:
                obj.release()
        self._vao = self._vbo = None
        self._capacity = 0

    release = _free


class _DiscBatch:
    """The disc program and its instance stream; draws validated discs into the bound target."""

    def __init__(self, ctx: moderngl.Context):
        program = load_program("disc", ctx=ctx)
        self.stream = InstanceStream(ctx, program, _FLOATS_PER_DISC, "2f 1f 4f/i", ("in_center", "in_radius", "in_color"))

    def draw(self, target: Target, centers: np.ndarray, radii: np.ndarray, colors: np.ndarray,
             blend: str = "over") -> None:
        n = centers.shape[0]
        if n == 0:
            return
        staging = self.stream.staging(n)
        staging[:, 0:2] = centers
        staging[:, 2] = radii
        staging[:, 3:7] = colors
        target.use(blend)
        self.stream.draw(n, (target.width, target.height))

    def release(self) -> None:
        self.stream.release()


class LayerOwner:
    """What `DiscRenderer` and `mcflow.render.layer.CueLayer` share: one `Target` and the draw
    batches that feed it, released together (once), usable as a context manager."""

    def __init__(self, width: int, height: int, samples: int, ctx: moderngl.Context | None, owner: str):
        self.ctx = ctx if ctx is not None else get_context()
        self._target = Target(self.ctx, width, height, samples, owner)
        self.width, self.height, self.samples = self._target.width, self._target.height, self._target.samples
        self._discs = _DiscBatch(self.ctx)
        self._batches: list = [self._discs]
        self._released = False

    def _check(self) -> None:
        if self._released:
            raise RuntimeError(f"{type(self).__name__} used after release()")

    def release(self) -> None:
        """Free the GL objects; the object cannot be used afterwards. Safe to call twice."""
        if self._released:
            return
        for batch in self._batches:
            batch.release()
        self._target.release()
        self._released = True

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


class DiscRenderer(LayerOwner):
    """Draws batches of anti-aliased translucent discs into a premultiplied RGBA layer.

    GL objects (framebuffer, instance buffer) live as long as the renderer and
    are reused between calls; call `release` or use it as a context manager.
    To draw discs and ghost lines into one layer use `mcflow.render.layer.CueLayer`
    (the same disc code).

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
        super().__init__(width, height, samples, ctx, "disc renderer")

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
        self._check()
        centers, radii, colors = as_inputs(centers, radii, colors)
        out = self._target.check_out(out)
        if clear:
            self._target.clear()
        self._discs.draw(self._target, centers, radii, colors)
        self._target.read(out)
        check_gl_error(f"drawing {centers.shape[0]} discs", self.ctx)
        return out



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
