"""Overlap of two smooth sections drawn as strokes (the ``omega`` term of the H-filter, paper Sec. 4.1,
Eq. (3)): the area both strokes of width ``w`` cover over the frames they share, measured on a lattice
of sampling lines, each stroke cut into intervals only over the frames and lines the pair shares.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from mcflow.cues.model import SmoothSection

# Sampling lines sit at (j + _PHASE) c. A line samples a stroke edge exactly unless the edge lies
# on the line; at this odd phase no round coordinate does (at phase 0 an integer one, e.g. the
# edge y = 30 of a horizontal stroke, would gain or lose a whole line of area).
_PHASE = 0.5123
# Above this many point pairs, proximity is tested with a k-d tree rather than a distance table.
DENSE_PAIRS = 1 << 16

class Lattice:
    """How strokes of width ``w`` are sampled, shared by every section of one call.

    Strokes are cut by parallel lines ``c = w / max(8, ceil(w))`` px apart (at most 1 px, and
    a divisor of ``w``): direction 0 uses the lines ``y = (j + _PHASE) c`` and measures x
    intervals on them, direction 1 the lines ``x = (j + _PHASE) c`` and y intervals. The lines are
    the same for every pair, so a stroke is sampled the same way whatever it is compared with;
    along a line the cut is exact. The lines are laid end to end on one axis (line ``j`` covers
    ``[j span, (j + 1) span)``, measured from ``origin``) so that areas reduce to 1-D unions.
    """

    __slots__ = ("c", "origin", "r", "span")

    def __init__(self, w: float, geoms: Sequence[StrokeGeometry]):
        self.r = 0.5 * w
        self.c = w / max(8, math.ceil(w))
        self.origin, self.span = [], []
        for d in (0, 1):
            lo = min(g.box[d] for g in geoms) - self.r - 1.0
            hi = max(g.box[2 + d] for g in geoms) + self.r + 1.0
            self.origin.append(lo)
            self.span.append(hi - lo + 1.0)


class StrokeGeometry:
    """One section as the overlap measure sees it, built lazily, at most once per call.

    A stroke of width ``w`` along the curve is the union of discs of radius ``w / 2`` centred on
    it. The discs are placed at least every ``c`` px of arc length and at every frame's position
    ``G(g(t))``, so the stretch traced over frames ``lo..hi`` is a contiguous run of discs (the
    gaps between discs thin the stroke by under 1 % of its width). The discs a pair shares are cut
    by the lattice lines into intervals when that pair is measured (:meth:`cuts`).
    """

    __slots__ = ("_section", "box", "boxes", "frame_k", "t0", "t1", "xy")

    def __init__(self, section: SmoothSection):
        self.t0 = int(section.t0)
        self.t1 = int(section.t1)
        curve = np.asarray(section.curve, np.float64)
        lo, hi = curve.min(axis=0), curve.max(axis=0)
        self.box = (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))
        self._section = section
        self.xy = None

    def build(self, lat: Lattice) -> None:
        if self.xy is not None:
            return
        curve = np.asarray(self._section.curve, np.float64)
        s_frames = np.clip(np.asarray(self._section.s, np.float64), 0.0, 1.0)
        # disc spacing <= c px even where the table is not quite evenly spaced
        longest = float(np.linalg.norm(np.diff(curve, axis=0), axis=1).max(initial=0.0))
        steps = max(1, math.ceil(longest * (len(curve) - 1) / lat.c))
        s_all = np.unique(np.concatenate([np.linspace(0.0, 1.0, steps + 1), s_frames]))
        frame_k = np.searchsorted(s_all, s_frames)
        u = np.linspace(0.0, 1.0, len(curve))
        self.xy = (np.interp(s_all, u, curve[:, 0]), np.interp(s_all, u, curve[:, 1]))
        self.frame_k = frame_k.tolist()
        # bounding box of the disc centres from each frame to the next (both included)
        head, nxt = frame_k[:-1], frame_k[1:]
        self.boxes = tuple(
            [np.minimum(np.minimum.reduceat(v, head), v[nxt]).tolist() for v in self.xy]
            + [np.maximum(np.maximum.reduceat(v, head), v[nxt]).tolist() for v in self.xy]
        )

    def cuts(self, d: int, lat: Lattice, k0: int, k1: int, j0: int, j1: int) -> tuple[np.ndarray, np.ndarray]:
        """``(lo, hi)``: the cuts of discs ``k0..k1`` by the lines ``j0..j1`` of direction ``d``,
        as keys on the laid-out axis, sorted by ``lo`` (ties in disc, then line order).

        Made for each pair from the stretch the two share, so the work and the memory are those
        of the pair, whatever the length of the sections or of the clip.
        """
        along, across = self.xy[d][k0 : k1 + 1], self.xy[1 - d][k0 : k1 + 1]
        c, r = lat.c, lat.r
        first = np.maximum(np.ceil((across - r) / c - _PHASE).astype(np.int64), j0)
        cnt = np.maximum(np.minimum(np.floor((across + r) / c - _PHASE).astype(np.int64), j1) - first + 1, 0)
        k = np.repeat(np.arange(len(along)), cnt)
        line = first[k] + np.arange(int(cnt.sum())) - (np.cumsum(cnt) - cnt)[k]
        half = np.sqrt(np.maximum(r * r - ((line + _PHASE) * c - across[k]) ** 2, 0.0))
        base = line * lat.span[d] + (along[k] - lat.origin[d])
        lo = base - half
        order = np.argsort(lo, kind="stable")
        return lo[order], (base + half)[order]

    def span_box(self, lo: int, hi: int) -> tuple[float, float, float, float]:
        """Bounding box ``(x0, y0, x1, y1)`` of the disc centres over frames ``lo..hi``."""
        i, j = lo - self.t0, hi - self.t0
        if i == j:
            k = self.frame_k[i]
            x, y = float(self.xy[0][k]), float(self.xy[1][k])
            return x, y, x, y
        x0, y0, x1, y1 = self.boxes
        return min(x0[i:j]), min(y0[i:j]), max(x1[i:j]), max(y1[i:j])


def apart(p: np.ndarray, q: np.ndarray, reach: float) -> bool:
    """True when no point of ``p`` (n, 2) lies within ``reach`` of a point of ``q`` (m, 2).

    All n m distances for small sets; a k-d tree of ``q`` beyond, so that two long strokes cost
    O((n + m) log m) time and O(n + m) memory rather than an n-by-m table.
    """
    if len(p) * len(q) <= DENSE_PAIRS:
        d2 = (p[:, None, 0] - q[None, :, 0]) ** 2 + (p[:, None, 1] - q[None, :, 1]) ** 2
        return bool(d2.min() > reach * reach)
    from scipy.spatial import cKDTree

    # nearest neighbours are exact: the same answer as the table, whatever the sizes
    dist, _ = cKDTree(q).query(p, k=1)
    return bool(dist.min() > reach)


def _union_sorted(lo: np.ndarray, hi: np.ndarray) -> float:
    """Total length of a union of intervals [lo, hi] given in order of ``lo``."""
    if len(lo) == 0:
        return 0.0
    # the union spans lo[0]..max(hi) less the gaps, each gap opening where an interval starts
    # beyond the reach of all earlier ones
    reach = np.maximum.accumulate(hi)
    gaps = np.maximum(lo[1:] - reach[:-1], 0.0).sum()
    return float(reach[-1] - lo[0] - gaps)


def overlap(a: StrokeGeometry, b: StrokeGeometry, lat: Lattice) -> float:
    lo, hi = max(a.t0, b.t0), min(a.t1, b.t1)
    if lo > hi:
        return 0.0
    a.build(lat)
    b.build(lat)
    r, c = lat.r, lat.c
    ka = a.frame_k[lo - a.t0], a.frame_k[hi - a.t0]
    kb = b.frame_k[lo - b.t0], b.frame_k[hi - b.t0]
    ba, bb = a.span_box(lo, hi), b.span_box(lo, hi)
    if max(ba[0], bb[0]) - min(ba[2], bb[2]) >= 2 * r or max(ba[1], bb[1]) - min(ba[3], bb[3]) >= 2 * r:
        return 0.0
    # Strokes side by side (neighbouring trails) have overlapping boxes yet may be apart. Every
    # disc centre lies within (step - 1) c of a coarse sample, so coarse samples further apart
    # than w + 2 (step - 1) c prove the strokes disjoint.
    step = 1 + int(r / (2 * c))
    sl_a, sl_b = slice(ka[0], ka[1] + 1, step), slice(kb[0], kb[1] + 1, step)
    if apart(np.stack([a.xy[0][sl_a], a.xy[1][sl_a]], 1), np.stack([b.xy[0][sl_b], b.xy[1][sl_b]], 1),
              2 * r + 2 * (step - 1) * c):
        return 0.0
    # Cut across the strokes' longer extent: a line along a stroke would see its edges only
    # where they cross lines, which for a stroke parallel to them quantises its width to c.
    wide = max(ba[2], bb[2]) - min(ba[0], bb[0]) > max(ba[3], bb[3]) - min(ba[1], bb[1])
    d = 1 if wide else 0
    j0 = math.ceil((max(ba[1 - d], bb[1 - d]) - r) / c - _PHASE)
    j1 = math.floor((min(ba[3 - d], bb[3 - d]) + r) / c - _PHASE)
    if j1 < j0:
        return 0.0
    # only the lines where both strokes can be; |A n B| = |A| + |B| - |A u B| over them
    (la, ha), (lb, hb) = a.cuts(d, lat, *ka, j0, j1), b.cuts(d, lat, *kb, j0, j1)
    if len(la) == 0 or len(lb) == 0:
        return 0.0
    lo_ab = np.concatenate([la, lb])
    order = np.argsort(lo_ab, kind="stable")  # two sorted runs: a merge
    both = _union_sorted(lo_ab[order], np.concatenate([ha, hb])[order])
    inter = _union_sorted(la, ha) + _union_sorted(lb, hb) - both
    # keys are large (line * span), so a true 0 comes back as rounding noise of ~1e-9 px
    return inter * c if inter > 1e-6 else 0.0


def boxes_apart(a: StrokeGeometry, b: StrokeGeometry, w: float) -> bool:
    """True when the whole curves, drawn with width w, cannot touch (cheap pre-check)."""
    return (
        a.box[0] - b.box[2] > w
        or b.box[0] - a.box[2] > w
        or a.box[1] - b.box[3] > w
        or b.box[1] - a.box[3] > w
    )


def overlap_area(a: SmoothSection, b: SmoothSection, w: float) -> float:
    """Spatio-temporal overlap of two sections: the paper's per-pair term of ``omega``.

    Over the frames both sections exist, ``[max(t0), min(t1)]``, each section traces a stretch of
    its curve ``G(g(t))``; both stretches are drawn as strokes of width ``w`` (round caps and
    joins) and the area of their intersection is returned. Sections that share no frame overlap
    by exactly 0; sharing one frame gives the lens of two discs of diameter ``w``.

    Parameters
    ----------
    a, b : SmoothSection
        The two sections (compensated px, integer frames).
    w : float
        Stroke width, px (> 0).

    Returns
    -------
    float
        Intersected area, px^2: exact along parallel lines at most ``min(1, w / 8)`` px apart,
        summed over the lines (run across the strokes' longer extent), so within about 1 % for
        strokes longer than ``w`` (a lone disc: within 5 %). Exactly symmetric in ``a`` and ``b``.
    """
    if not w > 0:
        raise ValueError(f"overlap width w must be > 0 px, got {w}")
    ga, gb = StrokeGeometry(a), StrokeGeometry(b)
    return overlap(ga, gb, Lattice(float(w), (ga, gb)))
