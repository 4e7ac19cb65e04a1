"""The H-filter of paper Sec. 4.1, Eq. (3): choose which smooth sections get streak lines.

Starting from an empty selection ``sigma``, each step adds the remaining section ``x`` that
maximises the bracket of Eq. (3),

    alpha v(x) + beta L(x) - gamma D(x) - delta omega(x, sigma; w) + zeta rho(x),

and stops when the best bracket falls below a lower bound. ``omega`` is the largest overlap area
between ``x`` and any chosen section, both drawn as strokes of width ``w`` over the frames they
share. Only sections that co-exist in time are ever compared (found through an index of 16-frame
blocks), so the cost grows with the number of sections, not with its square; with a penalty
(``delta >= 0``) an overlap is measured only when the section concerned could otherwise be the
next one chosen. Memory is bounded too: two long strokes are tested for proximity with a k-d tree
rather than a table of all their distances, and a pair's strokes are cut into intervals only over
the frames and lines the two share, when that pair is measured. Nothing is cached across calls.
"""

from __future__ import annotations

import heapq
from collections.abc import Sequence

import numpy as np

from mcflow.cues.model import SectionSet, Selection, SmoothSection
from mcflow.cues.overlap import Lattice, StrokeGeometry, boxes_apart, overlap

# Frames per block of the index of which sections live when.
_BLOCK = 16


def section_terms(section: SmoothSection) -> tuple[float, float, float, float]:
    """The per-section terms of Eq. (3).

    Parameters
    ----------
    section : SmoothSection
        One smooth section (compensated px, integer frames).

    Returns
    -------
    v : float
        Mean speed ``L(x) / t(x)``, px per frame.
    L : float
        Arc length of the fitted curve, px.
    D : float
        Mean distance of the section's data points from the feature's convex hull, px.
    rho : float
        Mean absolute boundary curvature at the data points, 1/px.
    """
    return (
        float(section.speed),
        float(section.length),
        float(np.mean(section.hull_dist)),
        float(np.mean(section.curvature)),
    )


def h_filter(
    sections: Sequence[SmoothSection],
    *,
    alpha: float,
    beta: float,
    gamma: float,
    delta: float,
    zeta: float,
    w: float,
    lower_bound: float,
    max_count: int | None = None,
) -> list[tuple[int, float]]:
    """Eq. (3): the greedy selection of streak-line sections, each step adding the section that
    maximises ``alpha v + beta L - gamma D - delta omega + zeta rho``.

    Parameters
    ----------
    sections : sequence of SmoothSection
        Candidates (compensated px, integer frames).
    alpha, beta, gamma, delta, zeta : float
        Weights of mean speed (per px/frame), length (per px), hull distance (per px), overlap
        area (per px^2) and mean curvature (per 1/px).
    w : float
        Stroke width used to measure overlap, px (> 0).
    lower_bound : float
        Selection stops once the best remaining gain is below this.
    max_count : int, optional
        Stop after this many sections.

    Returns
    -------
    list of (int, float)
        ``(index into sections, gain)`` in the order the sections were added; the gain is the
        bracket of Eq. (3) at that step, so ``H`` is its running sum. Ties go to the lower index.
    """
    if not w > 0:
        raise ValueError(f"overlap width w must be > 0 px, got {w}")
    n = len(sections)
    limit = n if max_count is None else max(0, min(int(max_count), n))
    if n == 0 or limit == 0:
        return []
    geoms = [StrokeGeometry(x) for x in sections]
    lat = Lattice(float(w), geoms)
    base = []
    for x in sections:
        v, length, d, rho = section_terms(x)
        base.append(alpha * v + beta * length - gamma * d + zeta * rho)
    omega = [0.0] * n
    alive = [True] * n
    # With a penalty (delta >= 0) gains only fall as sections are chosen, so the heap may hold
    # stale keys that are upper bounds: a section's overlaps are measured only when it reaches
    # the front (and one that starts below the bound never is). A reward (delta < 0) makes gains
    # rise, so overlaps are measured as soon as a co-existing section is chosen.
    lazy = delta >= 0
    pending: list[list[int]] = [[] for _ in range(n)]
    heap = [(-base[i], i) for i in range(n) if not lazy or base[i] >= lower_bound]
    heapq.heapify(heap)
    candidates = [False] * n
    for _, i in heap:
        candidates[i] = True

    # candidates by the blocks of _BLOCK frames they live in: those co-existing with a section are
    # found among the blocks it spans, so the search costs what co-exists, however long the clip
    # or its longest section
    blocks: dict[int, list[int]] = {}
    for i in range(n):
        if candidates[i]:
            for k in range(geoms[i].t0 // _BLOCK, geoms[i].t1 // _BLOCK + 1):
                blocks.setdefault(k, []).append(i)

    def gain(i: int) -> float:
        return base[i] - delta * omega[i]

    def register(y: int) -> None:
        gy = geoms[y]
        near: set[int] = set()
        for k in range(gy.t0 // _BLOCK, gy.t1 // _BLOCK + 1):
            near.update(blocks.get(k, ()))
        for i in sorted(near):
            gi = geoms[i]
            if not (alive[i] and gi.t0 <= gy.t1 and gi.t1 >= gy.t0) or boxes_apart(gi, gy, w):
                continue
            if lazy:
                pending[i].append(y)
                continue
            ov = overlap(geoms[i], gy, lat)
            if ov > omega[i]:
                omega[i] = ov
                heapq.heappush(heap, (-gain(i), i))

    def front() -> int | None:
        """The remaining section with the largest gain (lowest index among equals), or None
        when that gain is below the bound."""
        while heap:
            neg, i = heap[0]
            if not alive[i] or (not lazy and -neg != gain(i)):
                heapq.heappop(heap)  # chosen already, or superseded by a higher gain
                continue
            if -neg < lower_bound:
                return None
            heapq.heappop(heap)
            if not pending[i]:
                return i
            # refresh only until i stops being the front-runner; what is left pending keeps
            # its key an upper bound of the true gain
            while pending[i]:
                omega[i] = max(omega[i], overlap(geoms[i], geoms[pending[i].pop()], lat))
                if heap and (-gain(i), i) > heap[0]:
                    break
            heapq.heappush(heap, (-gain(i), i))
        return None

    chosen: list[tuple[int, float]] = []
    while len(chosen) < limit:
        pick = front()
        if pick is None:
            break
        alive[pick] = False
        chosen.append((pick, gain(pick)))
        register(pick)
    return chosen


def select_sections(sections: SectionSet, **weights) -> Selection:
    """Run :func:`h_filter` over a clip's sections and package the result.

    Parameters
    ----------
    sections : SectionSet
        Every smooth section of the clip.
    **weights
        The keyword arguments of :func:`h_filter` (``alpha``, ``beta``, ``gamma``, ``delta``,
        ``zeta``, ``w``, ``lower_bound``, optionally ``max_count``), e.g. a style's ``select``.

    Returns
    -------
    Selection
        The chosen sections in the order they were added, with their indices and gains.
    """
    picked = h_filter(sections.sections, **weights)
    return Selection(
        frames=sections.frames,
        sections=tuple(sections.sections[i] for i, _ in picked),
        index=tuple(i for i, _ in picked),
        gains=tuple(g for _, g in picked),
    )
