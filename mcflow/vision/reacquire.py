"""Loss and re-acquisition (issue 13, item 3): what the tracker does once it no longer sees a feature.

A feature whose points lie mostly outside the image (its estimate has less than half of them
inside) is *lost*: nothing in the frame can confirm where it is, so the tracker stops guessing. It
reports the last pose it had, flags the frame ``lost`` (distinct from ``occluded``, whose pose is
interpolated between confident neighbours), learns nothing and does not move its motion model.

Every lost frame, and every frame of a run of low likelihood inside the image (the local search
may have settled on something else: a ball that went behind a box and came out while the tracker
stayed on the box), the tracker searches for the feature over a window that the time since its
last confident frame sets (:func:`gate`: the feature's size plus, per frame since, its speed then
and a quarter of its size; it covers the whole frame soon enough). There :func:`redetect` lets the
colour model's interior-minus-ring search and the appearance template each propose a centre; at
each, the pose is tried at several rotations (a feature that left turning comes back turned), the
most promising refined on Eq. (2) with the colour term, all four parameters free. The feature is
re-acquired only where that fit is confident (``L >= REACQUIRE``, which also needs most of its
points inside the image) and, inside the image, clearly better than the local estimate; its motion
model then restarts there at rest.
"""

from __future__ import annotations

import cv2
import numpy as np

from .appearance import template_scan
from .lcat import apply
from .lcat_fit import appearance_image

REACQUIRE = 0.75       # L a re-detection needs to end a loss
LOST_INSIDE = 0.5      # share of a feature's points inside the image below which it is lost
_ROTATIONS = 16        # rotations tried at the colour search's centre (the template: half as many)
_REFINED = 3           # template matches refined
_FINISHED = 2          # coarse fits refined on the fine appearance
COLOR_WEIGHT = 2.0 * np.log(2.0)   # the colour fit's cost when replaced, as Eq. (2)'s -ln L
COLOR_STRENGTH = 1.5   # the colour term's weight in LM, in photometric residuals per point


def map_points(q, center, pts) -> np.ndarray:
    """``pts`` (frame-F compensated) carried by the centred parameters ``q`` (log s, theta, u, v)."""
    s, th = np.exp(q[0]), q[1]
    c, sn = np.cos(th) * s, np.sin(th) * s
    d = pts - center
    return np.stack([c * d[:, 0] - sn * d[:, 1] + q[2], sn * d[:, 0] + c * d[:, 1] + q[3]], axis=1)


def crop_box(rgb, pts, pad) -> tuple[int, int, int, int]:
    """``(x0, y0, x1, y1)``: the image box round the points ``pts`` (image px) with ``pad`` px,
    clipped to the image (empty when they are all far outside it)."""
    h, w = rgb.shape[:2]
    x0 = int(max(np.floor(pts[:, 0].min() - pad), 0))
    y0 = int(max(np.floor(pts[:, 1].min() - pad), 0))
    x1 = int(min(np.ceil(pts[:, 0].max() + pad) + 1, w))
    y1 = int(min(np.ceil(pts[:, 1].max() + pad) + 1, h))
    return x0, y0, x1, y1


def pose_cost(f, q, fine, post, org, hinv, model=None) -> tuple[float, float]:
    """(cost, E): Eq. (2)'s ``E`` and ``-ln L = lambda E`` plus the colour fit on the same scale
    (both about 1.4 for a replaced feature), at pose ``q`` in the crop at image ``org`` (``fine``:
    its appearance at ``model``'s level, the fine one by default)."""
    e_p = (model or f.model).energy(q, fine, org, hinv)[0]
    return f.lam * e_p + COLOR_WEIGHT * f.color.normalized(q, post, org, hinv), e_p


def inside_fraction(f, q, hinv, shape) -> float:
    """The share of the feature's Eq. (2) points that pose ``q`` puts inside the image."""
    h, w = shape[:2]
    p = apply(hinv, map_points(q, f.center, f.model.points))
    ok = (p[:, 0] >= 0) & (p[:, 0] <= w - 1) & (p[:, 1] >= 0) & (p[:, 1] <= h - 1)
    return float(ok.mean()) if len(ok) else 0.0


def gate(f, hinv, shape) -> tuple[np.ndarray, float]:
    """``(centre, radius)``, image px of the current frame: where a feature not seen confidently for
    ``f.since_good`` frames can be (see the module docstring), clipped to the frame's diagonal."""
    c = apply(hinv, np.asarray(f.q_good[2:4], np.float64)[None])[0]
    reach = f.size + f.since_good * (float(np.linalg.norm(f.v_good)) + 0.25 * f.size)
    return c, float(min(reach, np.hypot(*shape[:2])))


def _starts(f, rgb, h_cur, hinv, centre, radius, coarse_sigma) -> tuple[np.ndarray, list[np.ndarray]]:
    """The probe pose (the last confident scale and rotation, at ``centre``) and the start poses
    within ``radius`` of it: the best matches of the appearance template turned to each of
    ``_ROTATIONS // 2`` angles, and at the colour search's centre the two of ``_ROTATIONS``
    rotations that fit the coarse appearance best."""
    probe = np.array(f.q_good, np.float64)
    probe[2:4] = apply(h_cur, np.asarray(centre, np.float64)[None])[0]
    turns = probe[1] + np.arange(_ROTATIONS // 2) * 4 * np.pi / _ROTATIONS
    poses = [np.array([probe[0], th, *probe[2:4]]) for th in turns]
    matches = template_scan(f.template, f.center, poses, rgb, h_cur, centre, radius)
    starts = [q for q, _ in sorted(matches, key=lambda m: m[1])[:_REFINED]]
    found = f.color.search(probe, rgb, hinv, radius, edges=True)
    if found is not None:
        c = apply(h_cur, found[0][None])[0]
        turned = [np.array([probe[0], probe[1] + k * 2 * np.pi / _ROTATIONS, c[0], c[1]]) for k in range(_ROTATIONS)]
        crop = _crop_at(f, rgb, turned[0], hinv, coarse_sigma)
        if crop is not None:
            coarse, org = crop[1], crop[3]
            starts += sorted(turned, key=lambda q: f.coarse.model.energy(q, coarse, org, hinv)[0])[:2]
    return probe, starts


def _crop_at(f, rgb, q, hinv, coarse_sigma):
    """The appearance (fine, coarse), colour posterior and origin of a crop of ``rgb`` round pose ``q``."""
    pts = apply(hinv, map_points(q, f.center, f.color.pts))
    x0, y0, x1, y1 = crop_box(rgb, pts, 0.5 * f.size + 6.0)
    if x1 - x0 < 2 or y1 - y0 < 2:
        return None
    sub = rgb[y0:y1, x0:x1]
    raw = appearance_image(sub, 0.0)
    return (cv2.GaussianBlur(raw, (0, 0), 1.0), cv2.GaussianBlur(raw, (0, 0), coarse_sigma),
            f.color.posterior(sub), (x0, y0))


def redetect(f, rgb, h_cur, coarse_sigma: float):
    """Search the :func:`gate` window for a feature not seen: ``(q, E, L)`` of the best confident
    pose (centred parameters, compensated), or None when nothing there matches well enough.

    Each start is refined at the last confident scale first (a feature out of sight keeps its
    size; a free scale at a poor start shrinks onto whatever part matches), then with all four
    parameters free."""
    hinv = np.linalg.inv(h_cur)
    probe, starts = _starts(f, rgb, h_cur, hinv, *gate(f, hinv, rgb.shape), coarse_sigma)
    held = (False, True, True, True)
    coarse_fits = []
    for q0 in starts:   # every start converges on the coarse appearance; the likeliest go on
        crop = _crop_at(f, rgb, q0, hinv, coarse_sigma)
        if crop is None:
            continue
        fine, coarse, post, org = crop
        extra = f.color.residuals(post, org, hinv, COLOR_STRENGTH * len(f.model.points))
        q1 = f.coarse.model.refine(q0, coarse, org, hinv, free=held, extra=extra)
        coarse_fits.append((pose_cost(f, q1, coarse, post, org, hinv, f.coarse.model)[0], len(coarse_fits), q1))
    best = None
    for _, _, q1 in sorted(coarse_fits)[:_FINISHED]:
        crop = _crop_at(f, rgb, q1, hinv, coarse_sigma)
        if crop is None:
            continue
        fine, coarse, post, org = crop
        extra = f.color.residuals(post, org, hinv, COLOR_STRENGTH * len(f.model.points))
        q2 = f.model.refine(f.model.refine(q1, fine, org, hinv, free=held, extra=extra), fine, org, hinv,
                            extra=extra)
        if not np.all(np.isfinite(q2)) or abs(q2[0] - probe[0]) > 0.7:
            continue   # a degenerate fit, or one at a size the feature never had
        cost, e = pose_cost(f, q2, fine, post, org, hinv)
        lik = min(float(np.exp(-f.lam * e)), inside_fraction(f, q2, hinv, rgb.shape))
        if best is None or cost < best[0]:
            best = (cost, q2, e, lik)
    if best is None or best[3] < REACQUIRE:
        return None
    return best[1], best[2], best[3]
