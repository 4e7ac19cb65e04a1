"""The deformation of one feature at one frame (paper Sec. 4.2): which cue, in which basis.

:class:`Deformation` maps points of a feature at frame t (compensated pixels) to their deformed
places, fixed by the feature's outline at t, for the style's ``deform.mode``:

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
from .deform_basis import CurveBasis, collision_basis, curvilinear_basis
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
        valid = ~np.asarray(track.occluded, bool) & ~np.asarray(track.lost, bool)
        return cls(centres, valid, tuple(sorted(collisions, key=lambda c: c.t)))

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


class Deformation:
    """One feature's deformation at one frame as a map of points (compensated pixels), fixed by its
    outline at that frame (:meth:`of`): the same map moves the feature's cell mesh, its outline and
    the mesh of its augmentation cues (Sec. 4.2: the cue cells are deformed with their feature).

    A point moves as the feature's own points do inside the square of half-side ``reach`` about
    the centroid, along the path's tangent and normal (the feature lies inside it); beyond it, with
    the displacement of the nearest point of that square. So a streak behind the feature follows
    its deformed edge, as a whole, and the map never folds far from the feature, where the
    curvilinear basis does not reach.
    """

    def __init__(self, mode: str, basis: CurveBasis, reach: float, *, k: float = 1.0, impact=None,
                 track=None, t: int = 0, style: DeformStyle | None = None):
        self.mode, self.basis, self.reach, self.k = mode, basis, float(reach), float(k)
        self._impact = impact          # (plane, k, weight, centre, low, foot, scale) or None
        self._track, self._t, self._style = track, int(t), style

    @classmethod
    def of(cls, outline: np.ndarray, track, t: int, motion: FeatureMotion, style: DeformStyle) -> "Deformation | None":
        """The deformation at frame ``t`` of the feature ``track`` whose ``outline`` at t (N, 2,
        compensated) it is; None where nothing moves (mode ``none``, or fewer than two measured
        frames near t for the path to carry a basis)."""
        pts = np.asarray(outline, np.float64).reshape(-1, 2)
        if style.mode == "none" or len(pts) == 0:
            return None
        if style.mode not in ("squash", "drag", "inertia"):
            raise ValueError(f"unknown deform mode {style.mode!r} (none, squash, drag, inertia)")
        lo, hi = motion.around(float(t))
        centre = motion.centres[min(max(int(t), 0), len(motion.centres) - 1)]
        radius = float(np.max(np.hypot(*(pts - centre).T))) if np.all(np.isfinite(centre)) else 0.0
        basis = curvilinear_basis(motion.centres, motion.valid, float(t), half_window=HALF_WINDOW,
                                  lo=lo, hi=hi, radius=radius)
        if basis is None:
            return None
        d = pts - basis.origin
        reach = float(np.max(np.abs(np.stack([d @ basis.tangent, d @ basis.normal])))) + 1.0
        if style.mode in ("drag", "inertia"):
            return cls(style.mode, basis, reach, track=track, t=t, style=style)
        k = stretch_factor(basis.speed, style.squash, style.v_min, style.v_max)
        near = _nearest(motion, float(t))
        if near is None:
            return cls("squash", basis, reach, k=k)
        # the frame the collision falls in (within half a frame) shows the contact itself: between
        # frames a fast feature would otherwise never be seen against the plane
        d = 0.0 if abs(float(t) - near.t) <= 0.5 else float(np.hypot(*(basis.origin - (near.x, near.y))))
        f = collision_weight(d, near.impact, style.extent)
        if f >= 1.0:
            return cls("squash", basis, reach, k=k)
        speed = max(float(np.hypot(*near.v_in)), float(np.hypot(*near.v_out)))
        plane = collision_basis((near.x, near.y), near.normal, near.impact)
        ki = stretch_factor(speed, style.squash, style.v_min, style.v_max)
        ah = plane.to_basis(pts)
        impact = [plane, ki, f, float(ah[:, 0].mean()), float(ah[:, 1].min()), np.zeros(2), 1.0]
        # the blend of Eq. (8) of two area-preserving maps is not one itself (a stretch along the
        # path halfway to a squash across it grows the feature): scaled back to the outline's area
        # about the foot on the plane of its middle, so what touches the plane still does
        after = blend(squash_stretch(pts, basis, k), impact_squash(pts, plane, ki, centre=impact[3], low=impact[4]), f)
        a0, a1 = _hull_area(pts), _hull_area(after)
        mid = after.mean(axis=0)
        impact[5] = mid - float((mid - plane.origin) @ plane.normal) * plane.normal
        impact[6] = float(np.sqrt(a0 / a1)) if a0 > 0 and a1 > 0 else 1.0
        return cls("squash", basis, reach, k=k, impact=tuple(impact))

    def _own(self, pts: np.ndarray) -> np.ndarray:
        """The map of the feature's own points (inside the square)."""
        if self.mode in ("drag", "inertia"):
            velocity, accel = point_rates(self._track, self._t, pts)
            rate = velocity if self.mode == "drag" else accel
            return drag(pts, rate, self.basis, self._style.drag_mass_px, self._style.rigidity)
        standard = squash_stretch(pts, self.basis, self.k)
        if self._impact is None:
            return standard
        plane, ki, f, centre, low, foot, scale = self._impact
        after = blend(standard, impact_squash(pts, plane, ki, centre=centre, low=low), f)
        return foot + scale * (after - foot)

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """(N, 2) compensated points -> their deformed places."""
        pts = np.asarray(points, np.float64).reshape(-1, 2)
        b = self.basis
        d = pts - b.origin
        along = np.clip(d @ b.tangent, -self.reach, self.reach)
        across = np.clip(d @ b.normal, -self.reach, self.reach)
        near = b.origin + along[:, None] * b.tangent + across[:, None] * b.normal
        return pts + (self._own(near) - near)


def _hull_area(pts: np.ndarray) -> float:
    import cv2

    if len(pts) < 3:
        return 0.0
    return float(cv2.contourArea(cv2.convexHull(np.asarray(pts, np.float32))))


def _nearest(motion: FeatureMotion, t: float):
    """The collision nearest in time to ``t`` (None without any)."""
    if not motion.collisions:
        return None
    return min(motion.collisions, key=lambda c: abs(c.t - t))


def frame_mapping(track, homography: np.ndarray, t: int, motion: FeatureMotion, style: DeformStyle):
    """The deformation of feature ``track`` at frame ``t`` as a map of frame-t pixels ((N, 2) ->
    (N, 2)): through the camera (``homography``: frame t -> compensated) into the compensated
    frame, deformed there (the :class:`Deformation` fixed by the feature's outline at t), and
    back. None where nothing moves, or where the feature is lost."""
    if track.lost[min(t, len(track) - 1)]:
        return None
    hom = np.asarray(homography, np.float64)
    outline = apply(hom, np.asarray(track.contour(t, hom), np.float64))
    found = Deformation.of(outline, track, t, motion, style)
    if found is None:
        return None
    inv = np.linalg.inv(hom)

    def moved(pixels: np.ndarray) -> np.ndarray:
        return apply(inv, found(apply(hom, np.asarray(pixels, np.float64))))

    return moved


_MOTIONS: dict = {}


def motions_of(tracks, collisions) -> dict:
    """Each feature's :class:`FeatureMotion` (``collisions``: the ``collisions`` node's value, or
    None), made once per pair of values and kept while they are the last asked for."""
    key = (id(tracks), id(collisions))
    if _MOTIONS.get("key") != key:
        found = collisions.features if collisions is not None else {}
        _MOTIONS.clear()
        _MOTIONS.update(key=key, refs=(tracks, collisions), motions={
            name: FeatureMotion.of(ft, found.get(name, ())) for name, ft in tracks.features.items()})
    return _MOTIONS["motions"]
