"""Deformation cues (paper Sec. 4.2, Eq. 5-9): squash and stretch along the curvilinear basis,
impact squash at collisions, drag and inertia. Pure functions of point arrays.

Every function maps points of the feature (compensated pixels, (N, 2)) to their deformed places;
a warp mesh moves its vertices through them.
"""

from __future__ import annotations

import numpy as np

from .deform_basis import CollisionBasis, CurveBasis


def stretch_factor(speed: float, strength: float, v_min: float, v_max: float) -> float:
    """Eq. (7): the stretch ``k`` from the centroid speed (px/frame).

    ``v`` is 0 below ``v_min``, 1 at and above ``v_max`` and linear between. The printed
    ``k = 1 + (K/2)(1 - cos(pi (v^2 + 1) / 2))`` gives ``1 + K/2`` at ``v = 0`` (a stretch at rest,
    against the text); it is read as an ease from ``k = 1`` at ``v = 0`` to ``k = 1 + K`` at
    ``v = 1``: ``k = 1 + (K/2)(1 - cos(pi v))`` (``../shared/PAPER-NOTES.md``).
    """
    if v_max <= v_min:
        v = 1.0 if speed >= v_max else 0.0
    else:
        v = float(np.clip((speed - v_min) / (v_max - v_min), 0.0, 1.0))
    return 1.0 + 0.5 * float(strength) * (1.0 - np.cos(np.pi * v))


def stretch_matrix(k: float) -> np.ndarray:
    """Eq. (6): ``A = diag(k, 1/k)``, the area-preserving differential scale of squash and stretch."""
    return np.diag([float(k), 1.0 / float(k)])


def squash_stretch(points: np.ndarray, basis: CurveBasis, k: float) -> np.ndarray:
    """Eq. (5): ``y = C(A C^-1(x))`` with ``A`` of Eq. (6): stretched by ``k`` along the path and
    squashed by ``1/k`` across it (area kept), about the centroid, bent along the arc."""
    rs = basis.to_basis(points)
    return basis.to_world(rs @ stretch_matrix(k).T)


def impact_squash(points: np.ndarray, basis: CollisionBasis, k: float, *, centre: float | None = None,
                  low: float | None = None) -> np.ndarray:
    """The collision deformation: squashed by ``1/k`` along the plane's normal and stretched by
    ``k`` along the plane (area kept), then shifted along the normal so the deformed feature's edge
    touches the plane: its lowest point, at height ``low`` above the plane, goes to height 0.

    ``centre`` (along the plane) and ``low`` are the feature's own; by default the points' mean
    and lowest height, for points that are the feature's outline.
    """
    ah = basis.to_basis(points)
    if centre is None:
        centre = float(ah[:, 0].mean()) if len(ah) else 0.0
    if low is None:
        low = float(ah[:, 1].min()) if len(ah) else 0.0
    out = np.empty_like(ah)
    out[:, 0] = centre + k * (ah[:, 0] - centre)
    out[:, 1] = (ah[:, 1] - low) / k
    return basis.to_world(out)


def collision_weight(distance: float, impact: float, extent: float) -> float:
    """The weight of Eq. (8), ``f(d) = sin(pi/2 min(1, d / (s D)))``: 0 at the collision point, 1
    at and beyond ``s D`` (the printed "argmin" is a plain min)."""
    reach = float(extent) * float(impact)
    if reach <= 0:
        return 1.0
    return float(np.sin(0.5 * np.pi * min(1.0, float(distance) / reach)))


def blend(standard: np.ndarray, collision: np.ndarray, weight: float) -> np.ndarray:
    """Eq. (8): ``f q + (1 - f) q'`` of the standard and the collision deformations."""
    return weight * np.asarray(standard) + (1.0 - weight) * np.asarray(collision)


def lag(rate: np.ndarray, mass: float, rigidity: float) -> np.ndarray:
    """Eq. (9): the offset ``F ((2/pi) atan|x'|)^P sign(x')`` of each point's rate along the path
    (velocity for drag, acceleration for inertia; px/frame, px/frame^2)."""
    rate = np.asarray(rate, np.float64)
    return float(mass) * ((2.0 / np.pi) * np.arctan(np.abs(rate))) ** float(rigidity) * np.sign(rate)


def drag(points: np.ndarray, rate: np.ndarray, basis: CurveBasis, mass: float, rigidity: float) -> np.ndarray:
    """Each point moved along the path by Eq. (9)'s ``lag`` of its rate there: ``r <- r - lag(v)``
    with its velocity for drag (the faster a point moves, the more it trails), and with its
    acceleration for inertia.

    For inertia the paper adds ``lag(a)`` where drag subtracts it. Taken literally that moves a
    stopping feature's points back (its acceleration points back) and a starting one's ahead: the
    opposite of inertia, and of what the text shows (a feature's parts running on as it stops). It
    is read as the same offset against the acceleration, ``r <- r - lag(a)``: a stopping feature's
    points overshoot, a starting one's lag.

    ``rate`` is (N, 2) per point, world px per frame (or per frame squared): its component along
    the path at the point is what counts.
    """
    rs = basis.to_basis(points)
    ahead = basis.tangent_at(rs[:, 0])
    along = np.sum(np.asarray(rate, np.float64).reshape(-1, 2) * ahead, axis=1)
    rs[:, 0] = rs[:, 0] - lag(along, mass, rigidity)
    return basis.to_world(rs)
