"""Per-frame op: the cue layer (premultiplied RGBA) for frame ``t``.

Until the augmentation pipeline (trails, sections, H-filter) exists, streaks
are swept along each feature's centroid path from the ``track`` input,
attached to its trailing edge (Sec. 4.1: a translucent disc that grows
smaller and more transparent back in time, from ``G(g(t))`` to
``G(g(max(g'(0), t - Delta)))``).
"""

from __future__ import annotations

from typing import Annotated, Any

from ..engine.node import Frame, Style, node
from ..engine.types import Range


_RENDERERS: dict = {}


def _renderer(width: int, height: int):
    """One disc renderer per frame size, kept for the life of the process (one GL context)."""
    if (width, height) not in _RENDERERS:
        from ..render.discs import DiscRenderer

        _RENDERERS[(width, height)] = DiscRenderer(width, height)
    return _RENDERERS[(width, height)]


@node(per_frame=True, style={"streak": {}}, shaders=("disc",))
def render(t, frames: Frame, track, *, opacity: Annotated[float, Range(0, 1)] = 1.0, style: Style) -> Any:
    """Streak lines for frame t as a premultiplied RGBA layer; `opacity` scales every cue (0..1)."""
    import numpy as np

    from ..cues.streaks import streak_discs

    h, w = frames.shape[:2]
    centers, radii, colors, holes = [], [], [], []
    for path, now, radius in _paths(track, t, int(style["streak"]["duration"])):
        c, r, a = streak_discs(path, now, radius, style["streak"])
        centers.append(c)
        radii.append(r)
        colors.append(a)
        holes.append((path[now], radius))
    c = np.concatenate(centers) if centers else np.zeros((0, 2), np.float32)
    r = np.concatenate(radii) if radii else np.zeros(0, np.float32)
    col = np.concatenate(colors) if colors else np.zeros((0, 4), np.float32)
    col[:, 3] *= opacity
    layer = _renderer(w, h).render(c, r, col)
    # the feature itself sits in front of its own cues (Sec. 4: deformation cell over augmentation cell)
    yy, xx = np.ogrid[:h, :w]
    for (cx, cy), rad in holes:
        inside = (xx - cx) ** 2 + (yy - cy) ** 2 <= rad * rad
        layer[inside] = 0
    return layer


def _paths(track, t: int, span: int):
    """Per feature: its centroid path in image pixels over frames t - span .. t (no more is needed,
    and a TrackSet's centroids are computed per frame), the index of frame t in it, and the
    feature's radius at t; from a `track` node's TrackSet or from `synthetic_truth`."""
    import numpy as np

    from ..vision.outlines import polygon_area
    from ..vision.tracks import TrackSet

    if isinstance(track, TrackSet):
        for ft in track.features.values():
            now = min(t, len(ft) - 1)
            lo = max(0, now - span)
            r0 = float(np.sqrt(abs(polygon_area(ft.contour_ref)) / np.pi))
            yield ft.centroid(track.homographies, range(lo, now + 1)), now - lo, r0 * float(ft.lcat[now, 0])
    else:
        for feat in track["features"].values():
            yield feat["center"], min(t, len(feat["center"]) - 1), feat["radius"]
