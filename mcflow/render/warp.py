"""Warp meshes (paper Sec. 4.2): a feature's cell drawn on a grid whose vertices a deformation
moved (``shaders/warp_mesh.glsl``).

The grid covers the cell's box edge to edge (pixel edges at -0.5 and w - 0.5), its vertices
:data:`STEP` px apart; a deformation is given as the vertices' new places in the frame. The cell
(premultiplied RGBA) is the texture, sampled bilinearly; the result is read back as a premultiplied
box of the frame, to composite with :func:`mcflow.render.composite.over`.
"""

from __future__ import annotations

from typing import Callable

import moderngl
import numpy as np

from .context import check_gl_error, get_context
from .discs import Target
from .programs import load_program

STEP = 4.0          # px between mesh vertices (the bench measures outline error against it)


def grid(width: int, height: int, step: float = STEP) -> tuple[np.ndarray, np.ndarray]:
    """A mesh over a ``width`` x ``height`` cell: vertices (N, 2) in cell pixels, from its top-left
    pixel edge to its bottom-right one, at most ``step`` apart, and triangles (M, 3) int32."""
    nx = max(int(np.ceil(width / step)), 1) + 1
    ny = max(int(np.ceil(height / step)), 1) + 1
    xs = np.linspace(-0.5, width - 0.5, nx)
    ys = np.linspace(-0.5, height - 0.5, ny)
    gx, gy = np.meshgrid(xs, ys)
    verts = np.stack([gx.ravel(), gy.ravel()], axis=1)
    idx = np.arange(nx * ny).reshape(ny, nx)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    tris = np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, c], 1)]).astype(np.int32)
    return verts, tris


class WarpMesh:
    """Draws warped cells into a frame-sized premultiplied framebuffer and reads back their boxes.

    Parameters
    ----------
    width, height : the frame size.
    ctx : defaults to the process context (:func:`mcflow.render.context.get_context`).
    """

    def __init__(self, width: int, height: int, ctx: moderngl.Context | None = None):
        self.ctx = ctx or get_context()
        self.size = (int(width), int(height))
        self._target = Target(self.ctx, width, height, 0, "warp mesh")
        self._program = load_program("warp_mesh", ctx=self.ctx)

    def warp_layer(self, layer: np.ndarray, moved: Callable[[np.ndarray], np.ndarray], *,
                   step: float = STEP) -> np.ndarray:
        """A frame-sized premultiplied RGBA ``layer`` warped whole by ``moved`` (frame pixels ->
        frame pixels): only the box of its non-empty pixels is meshed. (H, W, 4) uint8."""
        return self.warp_box(layer, moved, step=step)[0]

    def warp_box(self, layer: np.ndarray, moved: Callable[[np.ndarray], np.ndarray], *,
                 within: tuple[int, int, int, int] | None = None,
                 step: float = STEP) -> tuple[np.ndarray, tuple[int, int, int, int]]:
        """:meth:`warp_layer`, and the box ``(x0, y0, x1, y1)`` of the result that can be lit.
        ``within``, where given, is a box outside which ``layer`` is known to be empty (looked
        in for its pixels instead of the whole frame; the result is the same)."""
        import cv2

        out = np.zeros_like(layer)
        h, w = layer.shape[:2]
        wx, wy, wx1, wy1 = within if within is not None else (0, 0, w, h)
        bx, by, bw, bh = cv2.boundingRect(np.ascontiguousarray(layer[wy:wy1, wx:wx1, 3])) if wx1 > wx and wy1 > wy \
            else (0, 0, 0, 0)
        if bw == 0:
            return out, (0, 0, 0, 0)
        bx, by = bx + wx, by + wy      # one empty pixel round it: the bilinear edge fades to nothing
        x0, y0 = max(bx - 1, 0), max(by - 1, 0)
        x1, y1 = min(bx + bw + 1, w), min(by + bh + 1, h)
        got = self.draw(layer[y0:y1, x0:x1], moved, origin=(x0, y0), step=step)
        if got is None:
            return out, (0, 0, 0, 0)
        gx, gy, rgba = got
        out[gy:gy + rgba.shape[0], gx:gx + rgba.shape[1]] = rgba
        return out, (gx, gy, gx + rgba.shape[1], gy + rgba.shape[0])

    def draw(self, cell: np.ndarray, moved: Callable[[np.ndarray], np.ndarray], *,
             origin: tuple[int, int] = (0, 0), step: float = STEP) -> tuple[int, int, np.ndarray] | None:
        """Warp one cell.

        Parameters
        ----------
        cell : (h, w, 4) uint8 premultiplied RGBA.
        moved : maps (N, 2) frame pixels of the cell's mesh vertices (the cell's top-left pixel at
            ``origin``) to their deformed places, frame pixels.
        step : px between mesh vertices.

        Returns
        -------
        ``(x0, y0, rgba)``: the warped cell over its box of the frame (premultiplied), or None
        where it lands outside the frame.
        """
        cell = np.ascontiguousarray(cell, np.uint8)
        h, w = cell.shape[:2]
        src, tris = grid(w, h, step)
        dst = np.asarray(moved(src + np.asarray(origin, np.float64)), np.float64).reshape(-1, 2)
        if not np.all(np.isfinite(dst)):
            raise ValueError("the deformation moved a mesh vertex to a non-finite place")
        fw, fh = self.size
        x0, y0 = max(int(np.floor(dst[:, 0].min())), 0), max(int(np.floor(dst[:, 1].min())), 0)
        x1, y1 = min(int(np.ceil(dst[:, 0].max())) + 1, fw), min(int(np.ceil(dst[:, 1].max())) + 1, fh)
        if x0 >= x1 or y0 >= y1:
            return None
        ctx = self.ctx
        tex = ctx.texture((w, h), 4, data=cell.tobytes())
        tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
        tex.repeat_x = tex.repeat_y = False
        vbo = ctx.buffer(np.concatenate([dst, src], axis=1).astype(np.float32).tobytes())
        ibo = ctx.buffer(tris.tobytes())
        vao = ctx.vertex_array(self._program, [(vbo, "2f 2f", "in_pos", "in_src")], index_buffer=ibo,
                               index_element_size=4)
        try:
            self._target.clear()
            self._target.use("over")
            self._program["u_resolution"].value = (float(fw), float(fh))
            self._program["u_cell_size"].value = (float(w), float(h))
            self._program["u_cell"].value = 0
            tex.use(0)
            vao.render(moderngl.TRIANGLES)
            out = np.empty((y1 - y0, x1 - x0, 4), np.uint8)
            self._target.fbo.read_into(out, viewport=(x0, y0, x1 - x0, y1 - y0), components=4,
                                       dtype="f1", alignment=1)
            check_gl_error("drawing a warp mesh", ctx)
        finally:
            for obj in (vao, ibo, vbo, tex):
                obj.release()
        return x0, y0, out

    def release(self) -> None:
        self._target.release()


_SHARED: dict = {}


def shared_mesh(width: int, height: int) -> WarpMesh:
    """One :class:`WarpMesh` per frame size, kept for the life of the process (one GL context)."""
    if (width, height) not in _SHARED:
        _SHARED[(width, height)] = WarpMesh(width, height)
    return _SHARED[(width, height)]
