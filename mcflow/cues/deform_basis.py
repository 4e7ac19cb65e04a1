"""Deformation bases (paper Sec. 4.2): the curvilinear space along a feature's centroid path
(Eq. 4) and the collision basis at a collision.

At an instant t a local window of the centroid trajectory, a fixed number of frames either side
(so its spatial width is proportional to the centroid's speed, as the paper has it) and never
across a collision (the path breaks there), is fitted with a second-order path per axis. The
basis is that path's osculating arc at t: the circle through the centroid with the path's
tangent and curvature there (a straight line where it does not bend). A point of the world is
``x(r, s) = mu(r) + s n(r)``: ``r`` the arc length from the centroid at t (negative behind it),
``s`` the signed distance along the unit normal ``n(r)`` (the tangent turned a quarter
anticlockwise in image axes, y down). Its inverse ``C^-1`` (the paper keeps a look-up table) is
then exact and closed-form.

Why the osculating arc rather than the sampled window itself: a feature is bent along the arc it
occupies, a few of its own radii long, and what the window holds beyond that (an apex a few frames
on, where the path folds back on itself) would give some of its points two feet on the path and
tear it apart. For the same reason the curvature is held to at most ``1 / (3 R)`` for a feature
of radius ``R``: the centre of the arc stays outside the feature however it is stretched, so the
space never folds over it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CurveBasis:
    """Eq. (4) at one instant: the arc through ``origin`` (the centroid at t, compensated pixels)
    along the unit ``tangent`` with signed ``curvature`` (1/px, positive where it turns towards
    the normal), and the centroid's ``speed`` at t (px/frame)."""

    origin: np.ndarray
    tangent: np.ndarray
    curvature: float
    speed: float

    @property
    def normal(self) -> np.ndarray:
        return np.array([-self.tangent[1], self.tangent[0]])

    def _circle(self):
        rho = 1.0 / abs(self.curvature)
        centre = self.origin + self.normal / self.curvature
        return rho, centre, (self.origin - centre) / rho, np.sign(self.curvature)

    def to_world(self, rs: np.ndarray) -> np.ndarray:
        """``C``: (N, 2) basis coordinates ``(r, s)`` -> (N, 2) world points."""
        rs = np.asarray(rs, np.float64).reshape(-1, 2)
        if abs(self.curvature) < 1e-12:
            return self.origin + rs[:, :1] * self.tangent + rs[:, 1:2] * self.normal
        rho, centre, e1, sign = self._circle()
        th = rs[:, 0] / rho
        radial = np.cos(th)[:, None] * e1 + np.sin(th)[:, None] * self.tangent
        return centre + (rho - sign * rs[:, 1])[:, None] * radial

    def to_basis(self, xy: np.ndarray) -> np.ndarray:
        """``C^-1``: (N, 2) world points -> (N, 2) ``(r, s)``."""
        x = np.asarray(xy, np.float64).reshape(-1, 2)
        if abs(self.curvature) < 1e-12:
            d = x - self.origin
            return np.stack([d @ self.tangent, d @ self.normal], axis=1)
        rho, centre, e1, sign = self._circle()
        d = x - centre
        th = np.arctan2(d @ self.tangent, d @ e1)
        return np.stack([rho * th, sign * (rho - np.hypot(d[:, 0], d[:, 1]))], axis=1)

    def tangent_at(self, r: np.ndarray) -> np.ndarray:
        """(N, 2) unit tangents of the arc at arc lengths ``r``."""
        r = np.asarray(r, np.float64).reshape(-1)
        th = r * self.curvature
        t, n = self.tangent, self.normal
        return np.cos(th)[:, None] * t + np.sin(th)[:, None] * n


def curvilinear_basis(centres: np.ndarray, valid: np.ndarray, t: float, *, half_window: float = 4.0,
                      lo: float = -np.inf, hi: float = np.inf, radius: float = 0.0) -> CurveBasis | None:
    """Eq. (4): the curvilinear basis ``x_t(r, s) = mu(r) + s n(r)`` at instant ``t`` from a
    centroid trajectory (the module docstring says how it is made).

    Parameters
    ----------
    centres : (T, 2) centroid per frame (compensated pixels); ``valid`` (T,) where it is measured.
    t : the instant (frames, may be fractional).
    half_window : frames either side of ``t`` the local path is fitted over.
    lo, hi : the collisions before and after ``t`` (instants): the window stops at them.
    radius : px, how far the feature reaches from its centroid: the arc's curvature is held to at
        most ``1 / (3 radius)``.

    Returns
    -------
    The basis, or None where fewer than two valid frames lie in the window.
    """
    c = np.asarray(centres, np.float64)
    ok = np.asarray(valid, bool) & np.all(np.isfinite(c), axis=1)
    a, b = max(t - half_window, lo), min(t + half_window, hi)
    frames = np.arange(len(c))
    ks = np.flatnonzero(ok & (frames >= a - 1e-9) & (frames <= b + 1e-9))
    if len(ks) < 2:
        return None
    deg = 2 if len(ks) >= 3 else 1
    coef = np.polyfit(ks - t, c[ks], deg)                          # (deg+1, 2), time from t
    pos = coef[-1]
    vel = coef[-2]
    acc = 2.0 * coef[0] if deg == 2 else np.zeros(2)
    speed = float(np.hypot(*vel))
    if speed < 1e-9:
        return CurveBasis(pos, np.array([1.0, 0.0]), 0.0, 0.0)
    tangent = vel / speed
    kappa = float(vel[0] * acc[1] - vel[1] * acc[0]) / speed ** 3   # towards (-t_y, t_x) when positive
    if radius > 0:
        kappa = float(np.clip(kappa, -1.0 / (3.0 * radius), 1.0 / (3.0 * radius)))
    return CurveBasis(pos, tangent, kappa, speed)


@dataclass(frozen=True)
class CollisionBasis:
    """The orthonormal basis of a collision plane: ``origin`` the contact point (compensated
    pixels), ``normal`` the unit ordinate (away from the plane), the abscissa along the plane the
    normal turned a quarter clockwise."""

    origin: np.ndarray
    normal: np.ndarray

    @property
    def abscissa(self) -> np.ndarray:
        return np.array([self.normal[1], -self.normal[0]])

    def to_basis(self, xy: np.ndarray) -> np.ndarray:
        """(N, 2) world points -> (N, 2) (along the plane, height above it)."""
        q = np.asarray(xy, np.float64).reshape(-1, 2) - self.origin
        return np.stack([q @ self.abscissa, q @ self.normal], axis=1)

    def to_world(self, ah: np.ndarray) -> np.ndarray:
        ah = np.asarray(ah, np.float64).reshape(-1, 2)
        return self.origin + ah[:, :1] * self.abscissa + ah[:, 1:2] * self.normal


def collision_basis(point, normal, impact: float) -> CollisionBasis:
    """The basis of a collision whose centroid at impact is ``point``, with unit ``normal`` and
    impact parameter ``impact`` (D): its origin is the contact point ``point - D normal``."""
    n = np.asarray(normal, np.float64)
    n = n / np.hypot(*n)
    return CollisionBasis(np.asarray(point, np.float64) - float(impact) * n, n)
