"""Two features may not claim the same pixels (issue 13, item 2).

A tracker that has slid onto a look-alike reports a confident pose on the other object's pixels: two
features then sit on one object. After tracking, every frame where two features' outlines overlap
over more than half of the smaller one is a *shared claim*. The feature the occlusion evidence puts
behind (Sec. 3.2: the depth order's edge between the two) cannot be seen there, so it is marked
occluded and its pose interpolated from the frames around, as any occlusion is; without evidence
either way, the less confident of the two gives way. A part and its parent (:mod:`.parts`) may
overlap: a racket in front of the body is not a second claim on it.

A feature that gives way for several frames has slid onto the other's pixels; it is tracked again
(:func:`mcflow.vision.pipeline.track_clip`) with the other's outlines where it is seen
(:func:`claimed`) out of bounds (:func:`takes_claimed`), so that it coasts behind the other.
"""

from __future__ import annotations

import cv2
import numpy as np

from .reacquire import map_points

SHARED = 0.5   # overlap, as a share of the smaller outline's area, that makes a shared claim


def overlap(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection area of polygons ``a`` and ``b`` over the smaller one's area (rasterised at
    quarter-pixel precision in their common box); 0 when their boxes do not meet."""
    lo = np.maximum(a.min(axis=0), b.min(axis=0))
    hi = np.minimum(a.max(axis=0), b.max(axis=0))
    if np.any(hi <= lo):
        return 0.0
    x0, y0 = np.floor(np.minimum(a.min(axis=0), b.min(axis=0))).astype(int)
    x1, y1 = np.ceil(np.maximum(a.max(axis=0), b.max(axis=0))).astype(int) + 1
    scale = 4.0 if max(x1 - x0, y1 - y0) <= 256 else 1.0
    shape = (int((y1 - y0) * scale) + 1, int((x1 - x0) * scale) + 1)
    ma, mb = np.zeros(shape, np.uint8), np.zeros(shape, np.uint8)
    for m, p in ((ma, a), (mb, b)):
        cv2.fillPoly(m, [np.round((p - (x0, y0)) * scale).astype(np.int32)], 1)
    smaller = min(int(ma.sum()), int(mb.sum()))
    return float((ma & mb).sum()) / smaller if smaller else 0.0


def shared_claims(features: dict, in_front: set[tuple[str, str]], parents: dict[str, str] | None = None,
                  to_whom: dict | None = None) -> dict[str, np.ndarray]:
    """``{name: (T,) bool}``: the frames where ``name`` gives way to another feature's claim.

    ``features`` are :class:`~.tracks.FeatureTrack`; ``in_front`` holds ``(front, back)`` pairs
    (the depth order's edges); lost or already occluded frames are never claims. ``to_whom``, when
    given, is filled with ``{name: {other, ...}}``: the features ``name`` gave way to.
    """
    parents = parents or {}
    names = list(features)
    out = {n: np.zeros(len(features[n]), bool) for n in names}
    to_whom = {} if to_whom is None else to_whom
    joined = {(a, b) for a, b in parents.items()} | {(b, a) for a, b in parents.items()}
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            if (a, b) in joined:
                continue
            fa, fb = features[a], features[b]
            seen = ~(fa.lost | fb.lost | fa.occluded | fb.occluded)
            for t in np.flatnonzero(seen):
                if overlap(fa.contour(t), fb.contour(t)) <= SHARED:
                    continue
                if (a, b) in in_front:
                    back = b
                elif (b, a) in in_front:
                    back = a
                else:
                    back = a if fa.confidence[t] < fb.confidence[t] else b
                out[back][t] = True
                to_whom.setdefault(back, set()).add(b if back == a else a)
    return out


def claimed(avoid: dict, t: int) -> list[np.ndarray]:
    """The outlines (compensated) that the tracks ``avoid`` ({name: FeatureTrack}) claim at frame
    ``t``: where each is seen, neither occluded nor lost."""
    return [tr.contour(t) for tr in avoid.values() if not (tr.occluded[t] or tr.lost[t])]


def takes_claimed(outline: np.ndarray, claims: list[np.ndarray]) -> bool:
    """Whether ``outline`` would take over more than :data:`SHARED` of one of ``claims`` (or be
    mostly inside it)."""
    return any(overlap(outline, c) > SHARED for c in claims)


def unchanged_frames(order, feats: dict, resume: dict, avoid: dict) -> int:
    """How many frames of ``order`` a re-track resumed from an earlier run's record takes from it
    as it was (:func:`mcflow.vision.tracker.track_features`): up to the last kept state at least 2
    frames before the first whose recorded pose (of any of ``feats``, {name: TrackedFeature})
    ``avoid`` refuses; all of them when none is refused."""
    k = len(order)
    for i, t in enumerate(order):
        held = claimed(avoid, t)
        if held and any(not resume[n][t][4] and takes_claimed(map_points(resume[n][t][1], f.center, f.outline), held)
                        for n, f in feats.items()):
            k = max(i - 2, 0)
            break
    else:
        return k
    while k and any(resume[n][order[k - 1]][0] is None for n in feats):
        k -= 1
    return k
