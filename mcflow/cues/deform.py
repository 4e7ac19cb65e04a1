"""The deformation of one feature at one frame (paper Sec. 4.2): which cue, in which basis.

:func:`deform_points` maps points of a feature at frame t (compensated pixels) to their deformed
places, for the style's ``deform.mode``:

- ``squash``: squash and stretch along the curvilinear basis (Eq. 5-7), blended near a collision
  with the impact squash in the collision basis (Eq. 8), so the feature compresses against the
  plane and touches it;
- ``drag`` / ``inertia``: each point moved along the path by Eq. (9) of its own velocity or
  acceleration (from the feature's LCATs around t);
- ``none``: nothing moves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..vision.lcat import apply
from .deform_basis import collision_basis, curvilinear_basis
from .options import DeformStyle
from .squash import blend, collision_weight, drag, impact_squash, squash_stretch, stretch_factor

HALF_WINDOW = 4.0     # frames either side of t the curvilinear basis is fitted over


@dataclass(frozen=True)
class FeatureMotion:
    """What the deformation of one feature needs over the clip: its centroid per frame
    (compensated), where that is measured, and its collisions (compensated, by instant)."""

    centres: np.ndarray         # (T, 2)
    valid: np.ndarray           # (T,) bool
    collisions: tuple           # of mcflow.vision.collisions.Collision

    @classmethod
    def of(cls, track, collisions=()) -> "FeatureMotion":
        """From a :class:`mcflow.vision.tracks.FeatureTrack` and its collisions."""
        n = len(track)
        centres = np.stack([track.centroid_at(t) for t in range(n)]) if n else np.zeros((0, 2))
        return cls(centres, ~np.asarray(track.occluded, bool), tuple(sorted(collisions, key=lambda c: c.t)))

    def around(self, t: float) -> tuple[float, float]:
        """The instants of the collisions just before and just after ``t`` (or +-inf)."""
        ts = [c.t for c in self.collisions]
        lo = max([x for x in ts if x <= t], default=-np.inf)
        hi = min([x for x in ts if x > t], default=np.inf)
        return lo, hi


def point_rates(track, t: int, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocity and acceleration (px/frame, px/frame^2; compensated) of a feature's points at
    frame ``t``: each point carried through the feature's LCATs of frames t-1, t, t+1 (clipped to
    the track's ends)."""
    n = len(track)
    a, b = max(t - 1, 0), min(t + 1, n - 1)
    ref = apply(np.linalg.inv(track.matrix(t)), np.asarray(points, np.float64))
    pa, pt, pb = (apply(track.matrix(k), ref) for k in (a, t, b))
    span = max(b - a, 1)
    velocity = (pb - pa) / span
    accel = (pb - 2 * pt + pa) if (b - t == 1 and t - a == 1) else np.zeros_like(pt)
    return velocity, accel


def deform_points(points: np.ndarray, t: int, motion: FeatureMotion, style: DeformStyle,
                  rates: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """The deformed places of a feature's ``points`` at frame ``t`` (both (N, 2), compensated).

    ``rates`` are the points' velocity and acceleration (:func:`point_rates`), needed by
    ``drag`` and ``inertia``. Where the path cannot carry a basis (fewer than two measured frames
    near t) nothing moves.
    """
    pts = np.asarray(points, np.float64).reshape(-1, 2)
    if style.mode == "none" or len(pts) == 0:
        return pts.copy()
    lo, hi = motion.around(float(t))
    centre = motion.centres[min(max(int(t), 0), len(motion.centres) - 1)]
    radius = float(np.max(np.hypot(*(pts - centre).T))) if np.all(np.isfinite(centre)) else 0.0
    basis = curvilinear_basis(motion.centres, motion.valid, float(t), half_window=HALF_WINDOW,
                              lo=lo, hi=hi, radius=radius)
    if basis is None:
        return pts.copy()
    if style.mode in ("drag", "inertia"):
        if rates is None:
            raise ValueError(f"deform mode {style.mode!r} needs the points' velocity and acceleration")
        rate = rates[0] if style.mode == "drag" else rates[1]
        return drag(pts, rate, basis, style.drag_mass_px, style.rigidity)
    if style.mode != "squash":
        raise ValueError(f"unknown deform mode {style.mode!r} (none, squash, drag, inertia)")
    k = stretch_factor(basis.speed, style.squash, style.v_min, style.v_max)
    standard = squash_stretch(pts, basis, k)
    near = _nearest(motion, float(t))
    if near is None:
        return standard
    d = float(np.hypot(*(basis.origin - (near.x, near.y))))
    f = collision_weight(d, near.impact, style.extent)
    if f >= 1.0:
        return standard
    speed = max(float(np.hypot(*near.v_in)), float(np.hypot(*near.v_out)))
    plane = collision_basis((near.x, near.y), near.normal, near.impact)
    impact = impact_squash(pts, plane, stretch_factor(speed, style.squash, style.v_min, style.v_max))
    return keep_area(pts, blend(standard, impact, f), plane)


def _hull_area(pts: np.ndarray) -> float:
    import cv2

    if len(pts) < 3:
        return 0.0
    return float(cv2.contourArea(cv2.convexHull(np.asarray(pts, np.float32))))


def keep_area(before: np.ndarray, after: np.ndarray, plane) -> np.ndarray:
    """The blend of Eq. (8) of two area-preserving deformations is not one itself (a stretch
    along the path halfway to a squash across it grows the feature): scaled back to the area it
    had (its points' hull), about the foot on the collision plane of its middle, so what touches
    the plane still does."""
    a0, a1 = _hull_area(before), _hull_area(after)
    if a0 <= 0 or a1 <= 0:
        return after
    mid = after.mean(axis=0)
    foot = mid - float((mid - plane.origin) @ plane.normal) * plane.normal
    return foot + np.sqrt(a0 / a1) * (after - foot)


def _nearest(motion: FeatureMotion, t: float):
    """The collision nearest in time to ``t`` (None without any)."""
    if not motion.collisions:
        return None
    return min(motion.collisions, key=lambda c: abs(c.t - t))


def frame_mapping(track, homography: np.ndarray, t: int, motion: FeatureMotion, style: DeformStyle):
    """The deformation of feature ``track`` at frame ``t`` as a map of frame-t pixels ((N, 2) ->
    (N, 2)): through the camera (``homography``: frame t -> compensated) into the compensated
    frame, deformed there (:func:`deform_points`), and back."""
    hom = np.asarray(homography, np.float64)
    inv = np.linalg.inv(hom)

    def moved(pixels: np.ndarray) -> np.ndarray:
        world = apply(hom, np.asarray(pixels, np.float64))
        rates = point_rates(track, t, world) if style.mode in ("drag", "inertia") else None
        return apply(inv, deform_points(world, t, motion, style, rates))

    return moved
