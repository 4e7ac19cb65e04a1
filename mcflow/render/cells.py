"""Feature cells and the cell compositor (paper Sec. 4.4).

A *cell* is one feature cut out of its frame: premultiplied RGBA with an anti-aliased matte from the
feature's tracked contour (or, where the background plate grew each feature's hole by a margin, that
whole hole: what the outline missed of the feature goes with it), the occluding pixels in front of it (the occlusion template, Sec. 4.3)
re-textured with the feature's own colours from neighbouring frames (left out of the matte where
those are not known) and kept to go back on top, and what maps it to the camera-compensated frame
(the camera homography ``H_t``) and to the outline frame (the feature's LCAT ``M_t``), so a later
stage can warp it in compensated coordinates and put it back. A cell is kept in frame-t pixels:
cutting it out and compositing it back unchanged resamples nothing.

The composite of a frame: the background plate; the cells furthest first; the cue layer (each
feature's cues are already hidden inside every feature at least as near, and behind what stood in
front of it: :func:`mcflow.cues.frame.frame_cues`); and last the occluding pixels, which are never
covered. Everything is premultiplied "over" in 8-bit integers (:mod:`mcflow.render.composite`),
computed inside each cell's box only.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ..vision.occluders import colour_distance
from .composite import over, premultiply

SUPERSAMPLE = 8      # matte samples per pixel, per axis
FRONT_TOLERANCE = 20.0  # levels: how near the plate an occluding pixel is (the occluders' own tolerance)


@dataclass(frozen=True)
class Cell:
    """One feature at one frame (see the module docstring)."""

    feature: str
    depth: int
    x0: int
    y0: int
    rgba: np.ndarray          # (h, w, 4) uint8 premultiplied, frame-t pixels from (x0, y0)
    front: np.ndarray         # (h, w) bool: occluding pixels, composited back on top
    to_reference: np.ndarray  # 3x3: frame-t pixels -> compensated (reference) pixels, H_t
    lcat: np.ndarray          # 3x3: the feature's outline-frame compensated points -> frame t's, M_t

    @property
    def box(self):
        h, w = self.rgba.shape[:2]
        return np.s_[self.y0:self.y0 + h, self.x0:self.x0 + w]


def matte(contour: np.ndarray, size: tuple[int, int]) -> tuple[int, int, np.ndarray] | None:
    """Anti-aliased coverage of a closed polygon: ``(x0, y0, alpha)`` with ``alpha`` (h, w) uint8
    over its pixel box in a ``size = (width, height)`` frame, from :data:`SUPERSAMPLE` x
    :data:`SUPERSAMPLE` samples per pixel; None when it covers no pixel."""
    c = np.asarray(contour, np.float64).reshape(-1, 2)
    if len(c) < 3 or not np.all(np.isfinite(c)):
        return None
    w, h = size
    pad = 1
    x0, y0 = max(int(np.floor(c[:, 0].min())) - pad, 0), max(int(np.floor(c[:, 1].min())) - pad, 0)
    x1, y1 = min(int(np.ceil(c[:, 0].max())) + pad + 1, w), min(int(np.ceil(c[:, 1].max())) + pad + 1, h)
    if x1 <= x0 or y1 <= y0:
        return None
    s = SUPERSAMPLE
    big = np.zeros(((y1 - y0) * s, (x1 - x0) * s), np.uint8)
    # sample (i, j) of pixel (x, y) sits at (x - 0.5 + (i + 0.5) / s): pixel centres are at integers
    pts = np.round(((c - [x0, y0] + 0.5) * s - 0.5) * 16).astype(np.int32)
    cv2.fillPoly(big, [pts], 255, cv2.LINE_8, shift=4)
    # fillPoly takes the samples on a span's right and bottom ends too: one sample too many there
    big = cv2.erode(big, np.ones((2, 2), np.uint8), anchor=(0, 0), borderType=cv2.BORDER_CONSTANT, borderValue=0)
    alpha = cv2.resize(big, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)
    if not alpha.any():
        return None
    return x0, y0, alpha


def _hole_matte(ft, t: int, homographies, size: tuple[int, int], margin: float) -> tuple[int, int, np.ndarray] | None:
    """The matte of a cell that carries the plate's hole round its feature: the feature's pixels
    swept by its motion blur (:func:`mcflow.vision.plate.swept_mask`) grown by ``margin`` as the
    plate grew them, and one pixel more, all opaque (its edge falls where the plate is the frame,
    so it needs no softening); ``(x0, y0, alpha)`` as :func:`matte`."""
    from ..vision.plate import swept_mask

    inside = swept_mask(ft, t, homographies, size)
    box = cv2.boundingRect(inside.astype(np.uint8))
    if box[2] == 0:
        return None
    w, h = size
    m = int(np.ceil(margin)) + 1
    x0, y0 = max(box[0] - m - 1, 0), max(box[1] - m - 1, 0)
    x1, y1 = min(box[0] + box[2] + m + 1, w), min(box[1] + box[3] + m + 1, h)
    part = inside[y0:y1, x0:x1].astype(np.uint8)
    alpha = cv2.dilate(part, np.ones((2 * m + 1, 2 * m + 1), np.uint8)) * np.uint8(255)
    return (x0, y0, alpha) if alpha.any() else None


def cut_cells(frame: np.ndarray, tracks, t: int, *, depth=None, occlusion=None, margin: float = 0.0,
              plate: np.ndarray | None = None) -> list[Cell]:
    """Every tracked feature of frame ``t`` as a :class:`Cell`, furthest first.

    Parameters
    ----------
    frame : (H, W, 3) uint8, frame t.
    tracks : :class:`mcflow.vision.tracks.TrackSet`.
    depth : :class:`mcflow.depth.model.DepthOrder` or ``{feature: code}`` (0 nearest), or None.
    occlusion : :class:`mcflow.vision.occlusion_buffer.OcclusionSet`, or None: the pixels in front
        of each feature leave its matte and go back on top.
    margin : px the matte reaches beyond the tracked contour swept by its motion blur: the margin
        the background plate removed round each feature (``background.margin``), so what the
        tracked outline missed of the feature (its true edge, its blur) is in the cell and moves
        with it.
    plate : (H, W, 3) uint8, the background plate of frame t, or None: where given, an occluding
        pixel must look like it (an occluder is part of the static world, which the plate shows):
        one that does not is the feature's own (a template on its blur) and stays in its cell.
    """
    img = np.asarray(frame)
    h, w = img.shape[:2]
    codes = dict(getattr(depth, "codes", depth) or {})
    t_img = min(int(t), tracks.frames - 1)
    hom = np.asarray(tracks.homographies[t_img], np.float64)
    cells = []
    for name, ft in tracks.features.items():
        if t >= len(ft) or ft.lost[t]:
            continue
        contour = ft.contour(t, hom)
        cut = matte(contour, (w, h)) if margin <= 0 else _hole_matte(ft, t, tracks.homographies, (w, h), margin)
        if cut is None:
            continue
        x0, y0, alpha = cut
        box = np.s_[y0:y0 + alpha.shape[0], x0:x0 + alpha.shape[1]]
        front = np.zeros(alpha.shape, bool)
        colour, known = img[box], False
        if occlusion is not None and name in occlusion.front:
            whole = occlusion.in_front(name, t)
            front = whole[box]
            if plate is not None and front.any():
                front = front & (colour_distance(img[box], np.asarray(plate)[box]) <= FRONT_TOLERANCE)
            behind = occlusion.texture_behind(name, t)
            known = behind is not None and len(behind) == int(whole.sum())
            if known and front.any():
                # the feature's own texture behind the occluder (from the frames it showed there)
                texture = np.zeros(whole.shape + (3,), np.uint8)
                texture[whole] = behind
                colour = np.where(front[..., None], texture[box], colour)
        a = alpha if known else np.where(front, 0, alpha).astype(np.uint8)
        rgba = premultiply(np.concatenate([colour, a[..., None]], axis=2))
        cells.append(Cell(name, int(codes.get(name, 0)), x0, y0, rgba, front, hom.copy(), ft.matrix(t)))
    cells.sort(key=lambda c: (-c.depth, c.feature))
    return cells


def outline_only(cell: Cell, contour: np.ndarray) -> np.ndarray:
    """The cell's premultiplied RGBA inside the tracked ``contour`` (frame-t pixels) only: without
    the ring of the plate's margin round it, background that a warp would carry along as a halo."""
    h, w = cell.rgba.shape[:2]
    cut = matte(np.asarray(contour, np.float64) - (cell.x0, cell.y0), (w, h))
    alpha = np.zeros((h, w, 1), np.uint16)
    if cut is not None:
        x0, y0, a = cut
        alpha[y0:y0 + a.shape[0], x0:x0 + a.shape[1], 0] = a
    return ((cell.rgba.astype(np.uint16) * alpha + 127) // 255).astype(np.uint8)


def deformed(cell: Cell, contour: np.ndarray, moved, mesh) -> tuple[int, int, np.ndarray] | None:
    """A cell as its feature's deformation ``moved`` (frame pixels -> frame pixels, or None: no
    deformation) draws it, for :func:`composite_cells`' ``warp``: as it is where the map moves none
    of its mesh's vertices by a quarter pixel (below v_min the output is the input), else its
    tracked ``contour`` alone (:func:`outline_only`) on the warp ``mesh``
    (:class:`mcflow.render.warp.WarpMesh`)."""
    from .warp import grid

    if moved is None:
        return cell.x0, cell.y0, cell.rgba
    verts = grid(cell.rgba.shape[1], cell.rgba.shape[0])[0] + (cell.x0, cell.y0)
    dst = moved(verts)         # the mesh's vertices moved (draw makes the same mesh)
    if np.max(np.abs(dst - verts)) < 0.25:
        return cell.x0, cell.y0, cell.rgba
    return mesh.draw(outline_only(cell, contour), lambda _: dst, origin=(cell.x0, cell.y0))


def composite_cells(plate: np.ndarray, cells: list[Cell], layer: np.ndarray | None, frame: np.ndarray,
                    warp=None, in_front=None) -> np.ndarray:
    """The frame rebuilt: ``plate``, the ``cells`` in order (furthest first), the premultiplied cue
    ``layer`` (or None), then each cell's occluding pixels from ``frame`` on top. (H, W, 3) uint8.

    ``warp(cell)``, where given, deforms a cell: ``(x0, y0, rgba)``, the premultiplied box of the
    frame it now covers (None: it lands outside the frame), drawn in its place; what stands in
    front of it is not warped, and still goes on top. A deformed feature reaches beyond its own
    outline, so what goes on top is then also ``in_front(cell, covered)`` where given: (H, W) bool
    of the frame (or None), what stands in front of the feature where its warped cell now covers
    the frame or its own cell did (``covered``, (H, W) bool: what it uncovers shows the plate,
    resampled from other frames, which an occluder's own pixels must not give way to). The cue
    layer's cues are hidden inside the features as deformed by the same map
    (:func:`mcflow.cues.frame.frame_cues`), so it goes over the cells either way.
    """
    out = np.array(plate, np.uint8, copy=True)
    covers = []
    for c in cells:
        covered = None
        if warp is not None:
            got = warp(c)
            if got is not None:
                x0, y0, rgba = got
                region = out[y0:y0 + rgba.shape[0], x0:x0 + rgba.shape[1]]
                region[...] = over(rgba, region)
                covered = np.zeros(out.shape[:2], bool)
                covered[y0:y0 + rgba.shape[0], x0:x0 + rgba.shape[1]] = rgba[..., 3] > 0
                covered[c.box] |= c.rgba[..., 3] > 0
            covers.append(covered)
            continue
        region = out[c.box]
        region[...] = over(c.rgba, region)
        covers.append(None)
    if layer is not None:
        out = over(layer, out)
    src = np.asarray(frame)
    for c, covered in zip(cells, covers):
        if c.front.any():
            out[c.box][c.front] = src[c.box][c.front]
        more = in_front(c, covered) if in_front is not None and covered is not None else None
        if more is not None:
            out[more] = src[more]
    return out


def smeared(cell: Cell, ft, t: int, contour: np.ndarray, frames: float, samples: int,
            size: tuple[int, int]) -> tuple[int, int, np.ndarray] | None:
    """A cell as its feature's own motion blur draws it, for :func:`composite_cells`' ``warp``:
    the cell (its tracked ``contour`` alone, :func:`outline_only`) averaged over ``samples`` places
    along the feature's path over the last ``frames`` frames, each the cell carried by the
    feature's motion from ``t`` to that time (its LCAT, interpolated between frames, through the
    camera), premultiplied. ``(x0, y0, rgba)`` over its box of the frame (``size`` = (W, H)), or
    None where it lands outside. Times where the feature was lost, or before the clip, are left out."""
    own = outline_only(cell, contour).astype(np.float32)
    h, w = own.shape[:2]
    from ..vision.lcat import lcat_matrix

    ts = [t - frames * j / max(samples - 1, 1) for j in range(samples)] if samples > 1 and frames > 0 else [t]
    back = np.linalg.inv(cell.lcat)
    to_image = np.linalg.inv(cell.to_reference)
    shift = np.array([[1.0, 0.0, cell.x0], [0.0, 1.0, cell.y0], [0.0, 0.0, 1.0]])
    maps = []
    for tau in ts:
        if tau < 0 or ft.lost[int(np.floor(tau))] or ft.lost[int(np.ceil(tau))]:
            continue
        # cell pixels -> frame pixels at t -> compensated -> outline frame -> compensated at tau -> frame t
        maps.append(to_image @ lcat_matrix(*ft.lcat_at(tau)) @ back @ cell.to_reference @ shift)
    if not maps:
        return None
    if len(maps) == 1 and np.allclose(maps[0], shift, atol=1e-9):   # no motion to average: the cell as it is
        return cell.x0, cell.y0, np.clip(np.rint(own), 0, 255).astype(np.uint8)
    corners = np.array([[-0.5, -0.5, 1.0], [w - 0.5, -0.5, 1.0], [-0.5, h - 0.5, 1.0], [w - 0.5, h - 0.5, 1.0]])
    placed = np.concatenate([(m @ corners.T).T for m in maps])
    placed = placed[:, :2] / placed[:, 2:]
    fw, fh = size
    x0, y0 = max(int(np.floor(placed[:, 0].min())), 0), max(int(np.floor(placed[:, 1].min())), 0)
    x1, y1 = min(int(np.ceil(placed[:, 0].max())) + 1, fw), min(int(np.ceil(placed[:, 1].max())) + 1, fh)
    if x1 <= x0 or y1 <= y0:
        return None
    acc = np.zeros((y1 - y0, x1 - x0, 4), np.float32)
    origin = np.array([[1.0, 0.0, -x0], [0.0, 1.0, -y0], [0.0, 0.0, 1.0]])
    for m in maps:
        acc += cv2.warpPerspective(own, origin @ m, (x1 - x0, y1 - y0), flags=cv2.INTER_LINEAR,
                                   borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    acc /= len(maps)
    return x0, y0, np.clip(np.rint(acc), 0, 255).astype(np.uint8)
