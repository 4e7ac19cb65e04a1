"""The cue layer: one premultiplied RGBA framebuffer that streak discs and ghost lines are drawn
into, in call order (what the ``render`` op draws each frame into)."""

from __future__ import annotations

import moderngl
import numpy as np

from .context import check_gl_error
from .discs import LayerOwner
from .discs import as_inputs as _as_disc_inputs
from .lines import LineBatch, line_segments


class CueLayer(LayerOwner):
    """One premultiplied RGBA framebuffer that discs and lines are drawn into, in call order.

    Every draw blends with premultiplied "over" (``glBlendFunc(ONE, ONE_MINUS_SRC_ALPHA)``)
    onto what earlier calls left; `clear` makes the layer transparent (it starts so) and
    `read` copies it out. GL objects are reused between frames; call `release` or use
    the layer as a context manager.

    Parameters
    ----------
    width, height : int
        Layer size in pixels.
    samples : int, optional
        MSAA sample count (0, the default, draws single-sampled; discs and lines
        are anti-aliased analytically either way).
    ctx : moderngl.Context, optional
        Defaults to the process context from `mcflow.render.context.get_context`.
    """

    def __init__(self, width: int, height: int, *, samples: int = 0, ctx: moderngl.Context | None = None):
        super().__init__(width, height, samples, ctx, "cue layer")
        self._lines = LineBatch(self.ctx)
        self._batches.append(self._lines)

    def clear(self) -> None:
        """Make the whole layer transparent."""
        self._check()
        self._target.clear()

    def discs(self, centers: np.ndarray, radii: np.ndarray, colors: np.ndarray, *, blend: str = "over") -> None:
        """Draw anti-aliased discs over the layer, in array order.

        Same arguments and conventions as `mcflow.render.discs.DiscRenderer.render`:
        centres (N, 2) float32 pixels, radii (N,) pixels, colours (N, 4) or (4,)
        straight RGBA in 0..1. ``blend="max"`` keeps the per-channel maximum instead of
        compositing "over": the streak sweep, whose overlapping discs must not compound.
        """
        self._check()
        if blend not in ("over", "max"):
            raise ValueError(f"blend must be 'over' or 'max', got {blend!r}")
        centers, radii, colors = _as_disc_inputs(centers, radii, colors)
        self._discs.draw(self._target, centers, radii, colors, blend)
        check_gl_error(f"drawing {centers.shape[0]} discs into the cue layer", self.ctx)

    def lines(self, points, colors, widths, offsets, closed=None) -> None:
        """Draw wide anti-aliased polylines over the layer, polyline after polyline.

        Parameters
        ----------
        points : (N, 2) float32
            Vertices, (x, y) pixels, origin top-left, pixel centres at integers.
            A vertex within `MERGE_DISTANCE` of the one before it is merged into it.
        colors : (N, 4) or (4,) float32
            Straight RGBA in 0..1 per vertex (clamped); interpolated linearly along
            each segment (premultiplied, so a transparent vertex lends no colour).
        widths : (N,) or () float32
            Full stroke width in pixels per vertex, interpolated along each segment.
            Widths under 1 px are drawn 1 px wide with alpha scaled by the width
            (same ink); widths <= 0 draw nothing.
        offsets : (P + 1,) int
            Polyline p is ``points[offsets[p]:offsets[p + 1]]``; ``offsets[0] == 0``,
            ``offsets[-1] == N``, non-decreasing. A one-vertex polyline is a round dot
            of its width; an empty one draws nothing.
        closed : (P,) bool, optional
            Join polyline p's last vertex back to its first (needs 3 or more vertices).

        Notes
        -----
        The stroke is the set of points within w/2 of the polyline, with round joins
        and caps, and a 1 px linear edge ramp. Each pixel is blended once per
        polyline, except where non-adjacent segments overlap.
        """
        self._check()
        rows = line_segments(points, colors, widths, offsets, closed)
        self._lines.draw(self._target, rows)
        check_gl_error(f"drawing {rows.shape[0]} line segments into the cue layer", self.ctx)

    def read_box(self, box: tuple[int, int, int, int]) -> np.ndarray:
        """The layer as :meth:`read` gives it, read back only inside ``box`` (x0, y0, x1, y1): zero
        outside, which the caller knows holds nothing drawn."""
        self._check()
        out = np.zeros(self._target.shape, np.uint8)
        x0, y0, x1, y1 = box
        if x1 > x0 and y1 > y0:
            out[y0:y1, x0:x1] = self._target.read_box(x0, y0, x1, y1)
            check_gl_error("reading the cue layer back", self.ctx)
        return out

    def read(self, out: np.ndarray | None = None) -> np.ndarray:
        """Return the layer as (H, W, 4) uint8 premultiplied RGBA, row 0 = top (``out`` if given).

        ``out`` must be a C-contiguous (H, W, 4) uint8 array; reading into one
        avoids an allocation per frame.
        """
        self._check()
        out = self._target.check_out(out)
        self._target.read(out)
        check_gl_error("reading the cue layer back", self.ctx)
        return out


def render_lines(points, colors, widths, offsets, width: int, height: int, closed=None) -> np.ndarray:
    """Draw polylines into a fresh transparent ``(height, width, 4)`` uint8 premultiplied layer.

    One-shot form of `CueLayer.lines` (same arguments and conventions; row 0 = top);
    per-frame code should keep a `CueLayer` instead.
    """
    with CueLayer(width, height) as layer:
        layer.lines(points, colors, widths, offsets, closed)
        return layer.read()
