"""Deformation bases (paper Sec. 4.2): the curvilinear space along a feature's centroid path
(Eq. 4) and the collision basis at a collision.

At an instant t a local window of the centroid trajectory, a fixed number of frames either side
(so its spatial width is proportional to the centroid's speed, as the paper has it) and never
across a collision (the path breaks there), is fitted with a second-order path per axis and
sampled as a polyline. Beyond its ends it goes on straight along its end tangents, far enough to
carry the whole feature. A point of the world is ``x(r, s) = mu(r) + s n(r)``: ``r`` the arc length
from the centroid at t (negative behind it), ``s`` the signed distance along the unit normal
``n(r)`` (the tangent turned a quarter anticlockwise in image axes, y down). The normals are
interpolated linearly between the polyline's vertices, so the space has no seams; the inverse
``C^-1`` (the paper keeps it as a look-up table) is solved exactly on that model: on each segment
the point whose interpolated normal passes through ``x``, the nearest such.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_SAMPLES = 48        # polyline vertices over the fitted window


@dataclass(frozen=True)
class CurveBasis:
    """Eq. (4) at one instant: ``points`` (M, 2) the path's polyline (compensated pixels),
    ``arc`` (M,) the arc length at each vertex (0 at the centroid at t), ``normals`` (M, 2) unit
    normals at the vertices, ``speed`` the centroid's speed at t (px/frame)."""

    points: np.ndarray
    arc: np.ndarray
    normals: np.ndarray
    speed: float

    def to_world(self, rs: np.ndarray) -> np.ndarray:
        """``C``: (N, 2) basis coordinates ``(r, s)`` -> (N, 2) world points."""
        rs = np.asarray(rs, np.float64).reshape(-1, 2)
        i = np.clip(np.searchsorted(self.arc, rs[:, 0], side="right") - 1, 0, len(self.arc) - 2)
        a0, a1 = self.arc[i], self.arc[i + 1]
        u = (rs[:, 0] - a0) / np.maximum(a1 - a0, 1e-12)          # beyond the ends: < 0 or > 1, straight
        p = self.points[i] + u[:, None] * (self.points[i + 1] - self.points[i])
        n = self.normals[i] + np.clip(u, 0, 1)[:, None] * (self.normals[i + 1] - self.normals[i])
        return p + rs[:, 1:2] * n

    def to_basis(self, xy: np.ndarray) -> np.ndarray:
        """``C^-1``: (N, 2) world points -> (N, 2) ``(r, s)`` (exact on the interpolated normals)."""
        x = np.asarray(xy, np.float64).reshape(-1, 2)
        a, b = self.points[:-1], self.points[1:]                   # (S, 2) segments
        na, nb = self.normals[:-1], self.normals[1:]
        d, dn = b - a, nb - na
        q = x[:, None, :] - a[None]                                # (N, S, 2)

        def cross(p, r):
            return p[..., 0] * r[..., 1] - p[..., 1] * r[..., 0]

        # cross(n(u), q - u d) = 0, n(u) = na + u dn: c0 + c1 u + c2 u^2 = 0
        c0 = cross(na[None], q)
        c1 = cross(dn[None], q) - cross(na, d)[None]
        c2 = -np.broadcast_to(cross(dn, d)[None], c0.shape)
        u = np.full(c0.shape + (2,), np.nan)
        lin = np.abs(c2) < 1e-12
        with np.errstate(divide="ignore", invalid="ignore"):
            u[..., 0] = np.where(lin, -c0 / c1, np.nan)
            disc = c1 * c1 - 4 * c2 * c0
            root = np.sqrt(np.where(disc >= 0, disc, np.nan))
            # the numerically stable pair of roots
            qq = -0.5 * (c1 + np.copysign(root, c1))
            u[..., 0] = np.where(lin, u[..., 0], qq / c2)
            u[..., 1] = np.where(lin, np.nan, c0 / qq)
        first, last = 0, d.shape[0] - 1
        lo = np.full(d.shape[0], 0.0)
        hi = np.full(d.shape[0], 1.0)
        lo[first], hi[last] = -np.inf, np.inf                      # the straight ends go on
        ok = (u >= lo[None, :, None] - 1e-9) & (u <= hi[None, :, None] + 1e-9)
        uc = np.where(ok, u, np.nan)
        p = a[None, :, None, :] + uc[..., None] * d[None, :, None, :]
        n = na[None, :, None, :] + np.clip(uc, 0, 1)[..., None] * dn[None, :, None, :]
        off = x[:, None, None, :] - p
        s = np.sum(off * n, axis=-1) / np.maximum(np.sum(n * n, axis=-1), 1e-12)
        dist = np.where(np.isfinite(s), np.abs(s), np.inf).reshape(len(x), -1)
        k = np.argmin(dist, axis=1)
        seg = k // 2
        uu = uc.reshape(len(x), -1)[np.arange(len(x)), k]
        ss = s.reshape(len(x), -1)[np.arange(len(x)), k]
        lengths = self.arc[1:] - self.arc[:-1]
        r = self.arc[seg] + uu * lengths[seg]
        bad = ~np.isfinite(uu)
        if bad.any():                                              # no foot on any segment: the nearest vertex
            j = np.argmin(np.linalg.norm(x[bad, None, :] - self.points[None], axis=-1), axis=1)
            r[bad] = self.arc[j]
            ss[bad] = np.sum((x[bad] - self.points[j]) * self.normals[j], axis=1)
        return np.stack([r, ss], axis=1)


def _normals(points: np.ndarray) -> np.ndarray:
    """Unit vertex normals of a polyline: its tangents (central differences) turned a quarter."""
    t = np.gradient(points, axis=0)
    t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-12)
    return np.stack([-t[:, 1], t[:, 0]], axis=1)


def curvilinear_basis(centres: np.ndarray, valid: np.ndarray, t: float, *, half_window: float = 4.0,
                      lo: float = -np.inf, hi: float = np.inf, reach: float = 100.0) -> CurveBasis | None:
    """The curvilinear basis at instant ``t`` from a centroid trajectory.

    Parameters
    ----------
    centres : (T, 2) centroid per frame (compensated pixels); ``valid`` (T,) where it is measured.
    t : the instant (frames, may be fractional).
    half_window : frames either side of ``t`` the local path is fitted over.
    lo, hi : the collisions before and after ``t`` (instants): the window stops at them.
    reach : px the path goes on straight beyond each end of the window.

    Returns
    -------
    The basis, or None where fewer than two valid frames lie in the window.
    """
    c = np.asarray(centres, np.float64)
    ok = np.asarray(valid, bool) & np.all(np.isfinite(c), axis=1)
    a, b = max(t - half_window, lo), min(t + half_window, hi)
    ks = np.flatnonzero(ok & (np.arange(len(c)) >= np.floor(a)) & (np.arange(len(c)) <= np.ceil(b)))
    ks = ks[(ks >= a - 1e-9) & (ks <= b + 1e-9)] if len(ks) > 2 else ks
    if len(ks) < 2:
        return None
    deg = 2 if len(ks) >= 3 else 1
    coef = np.polyfit(ks - t, c[ks], deg)                          # (deg+1, 2), time from t
    ta, tb = min(float(ks[0]), t) - t, max(float(ks[-1]), t) - t
    taus = np.linspace(ta, tb, _SAMPLES)
    pts = np.stack([np.polyval(coef[:, i], taus) for i in range(2)], axis=1)
    vel = np.array([np.polyval(np.polyder(coef[:, i]), 0.0) for i in range(2)])
    speed = float(np.hypot(*vel))
    steps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    if steps.sum() < 1e-6:                       # at rest: any straight line will do; along x
        direction = vel / speed if speed > 1e-9 else np.array([1.0, 0.0])
        here = np.array([np.polyval(coef[:, i], 0.0) for i in range(2)])
        pts = here + np.outer(np.linspace(-1.0, 1.0, 3), direction)
    else:
        keep = np.r_[True, steps > 1e-9]
        pts = pts[keep]
    normals = _normals(pts)
    # straight on beyond each end, along the end tangents
    t0 = pts[1] - pts[0]
    t1 = pts[-1] - pts[-2]
    t0 /= np.hypot(*t0)
    t1 /= np.hypot(*t1)
    pts = np.vstack([pts[0] - reach * t0, pts, pts[-1] + reach * t1])
    normals = np.vstack([normals[0], normals, normals[-1]])
    arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))]
    here = np.array([np.polyval(coef[:, i], 0.0) for i in range(2)])
    basis = CurveBasis(pts, arc, normals, speed)
    r0 = basis.to_basis(here[None])[0, 0]
    return CurveBasis(pts, arc - r0, normals, speed)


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
