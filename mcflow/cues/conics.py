"""Conic fragments for smooth sections (paper Sec. 4.1): ellipse and parabola least-squares fits,
and orthogonal point-to-curve distances (:mod:`mcflow.cues.curves` projects onto them and
tabulates them by arc length).

Points are ``(x, y)`` pixels in any consistent frame (the sections use compensated coordinates),
origin top-left. Angles are radians from +x towards +y. Parameter layouts follow
:class:`mcflow.cues.model.SmoothSection`: ellipse ``(cx, cy, a, b, phi)``, parabola
``(ox, oy, phi, c0, c1, c2)`` with ``y' = c0 + c1 x' + c2 x'^2`` in the frame rotated by ``phi``
about ``(ox, oy)`` (``x' = cos(phi) dx + sin(phi) dy``, ``y' = -sin(phi) dx + cos(phi) dy``).
"""

from __future__ import annotations

import numpy as np

_MAX_AXIS = 1e5  # px: a larger ellipse is a straight stretch the parabola describes better
_GRID = 64  # coarse angles seeding the ellipse foot-point search


def as_points(points) -> np.ndarray:
    return np.asarray(points, dtype=np.float64).reshape(-1, 2)


def to_frame(origin, phi: float, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    c, s = np.cos(phi), np.sin(phi)
    dx, dy = p[:, 0] - origin[0], p[:, 1] - origin[1]
    return c * dx + s * dy, -s * dx + c * dy


def from_frame(origin, phi: float, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    c, s = np.cos(phi), np.sin(phi)
    return np.stack([origin[0] + c * u - s * v, origin[1] + s * u + c * v], 1)


def fit_ellipse(points, *, refine: bool = True) -> np.ndarray | None:
    """Direct least-squares ellipse fit (Fitzgibbon et al., Halir and Flusser's stable form), then
    Levenberg-Marquardt on the orthogonal distances: the algebraic fit alone is biased towards
    smaller, rounder ellipses on partial arcs (several % on a 120 degree arc at 0.3 px noise).

    Parameters
    ----------
    points : (n, 2) float array
        Points in pixels.
    refine : bool
        Run the geometric refinement (False: the direct fit alone, about 5x cheaper).

    Returns
    -------
    (5,) float64 or None
        ``(cx, cy, a, b, phi)``: centre (px), semi-axes with ``a >= b > 0`` (px) and the direction
        of the ``a`` axis, ``phi`` in [0, pi) (rad). None for fewer than 5 points, collinear or
        otherwise degenerate data, or a semi-axis over 1e5 px.
    """
    p = as_points(points)
    if len(p) < 5 or not np.all(np.isfinite(p)):
        return None
    # centring and unit scale keep the scatter matrices well conditioned
    m = p.mean(0)
    scale = np.sqrt(((p - m) ** 2).sum(1).mean() / 2.0)
    if not scale > 1e-12:
        return None
    x, y = ((p - m) / scale).T
    d1 = np.stack([x * x, x * y, y * y], 1)
    d2 = np.stack([x, y, np.ones_like(x)], 1)
    s1, s2, s3 = d1.T @ d1, d1.T @ d2, d2.T @ d2
    if np.linalg.cond(s3) > 1e12:
        return None
    t = -np.linalg.solve(s3, s2.T)
    reduced = s1 + s2 @ t
    # premultiply by the inverse of the 3x3 block of the constraint matrix 4ac - b^2
    reduced = np.stack([reduced[2] / 2.0, -reduced[1], reduced[0] / 2.0])
    w, v = np.linalg.eig(reduced)
    real = np.abs(w.imag) <= 1e-9 * max(1.0, float(np.abs(w).max()))
    w, v = w.real, v.real
    cond = 4.0 * v[0] * v[2] - v[1] ** 2
    good = np.flatnonzero(real & (cond > 0))
    if len(good) == 0:
        return None
    a1 = v[:, good[np.argmin(w[good])]]
    geo = _conic_to_ellipse(np.concatenate([a1, t @ a1]))
    if geo is None:
        return None
    cx, cy, a, b, phi = geo
    out = np.array([m[0] + scale * cx, m[1] + scale * cy, scale * a, scale * b, phi])
    if refine:
        out = _refine_ellipse(out, p)
    if not np.all(np.isfinite(out)) or out[2] > _MAX_AXIS or out[3] <= 0:
        return None
    return out


def _refine_ellipse(params: np.ndarray, p: np.ndarray, iters: int = 10) -> np.ndarray:
    """Levenberg-Marquardt on the signed orthogonal distances, the foot angles held at each step
    (their derivative vanishes at the foot, so the Jacobian needs no d theta / d params)."""

    def residual(e, start=None):
        th = ellipse_foot(e, p, start)
        a, b, phi = e[2:]
        c, s, ct, st = np.cos(phi), np.sin(phi), np.cos(th), np.sin(th)
        nl = np.stack([b * ct, a * st])
        nl /= np.maximum(np.linalg.norm(nl, axis=0), 1e-300)
        nw = np.stack([c * nl[0] - s * nl[1], s * nl[0] + c * nl[1]])
        r = ((p - ellipse_xy(e, th)) * nw.T).sum(1)
        jac = -np.stack([nw[0], nw[1], nl[0] * ct, nl[1] * st, -nl[0] * b * st + nl[1] * a * ct], 1)
        return r, jac, th

    e = np.asarray(params, np.float64).copy()
    r, jac, th = residual(e)
    sse, mu = float(r @ r), 1e-3
    for _ in range(iters):
        jtj, g = jac.T @ jac, jac.T @ r
        try:
            step = np.linalg.solve(jtj + mu * np.diag(np.diag(jtj) + 1e-12), -g)
        except np.linalg.LinAlgError:
            break
        trial = e + step
        if trial[2] <= 0 or trial[3] <= 0 or not np.all(np.isfinite(trial)):
            mu *= 4.0
            continue
        r2, jac2, th2 = residual(trial, th)
        sse2 = float(r2 @ r2)
        if sse2 < sse:
            done = sse - sse2 <= 1e-9 * sse + 1e-24
            e, r, jac, th, sse, mu = trial, r2, jac2, th2, sse2, mu / 3.0
            if done:
                break
        else:
            mu *= 4.0
            if mu > 1e8:
                break
    if e[3] > e[2]:
        e[2], e[3], e[4] = e[3], e[2], e[4] + np.pi / 2
    e[4] %= np.pi
    return e


def _conic_to_ellipse(k: np.ndarray) -> tuple[float, ...] | None:
    """Geometric parameters of ``A x^2 + B xy + C y^2 + D x + E y + F = 0`` (None if no real ellipse)."""
    A, B, C, D, E, F = k
    q = np.array([[A, B / 2.0], [B / 2.0, C]])
    if np.linalg.det(q) <= 0:
        return None
    x0, y0 = np.linalg.solve(2.0 * q, [-D, -E])
    f0 = F + (D * x0 + E * y0) / 2.0
    lam, vec = np.linalg.eigh(q)
    r = -f0 / lam
    if np.any(r <= 0):
        return None
    i = int(np.argmax(r))
    phi = float(np.arctan2(vec[1, i], vec[0, i]) % np.pi)
    return float(x0), float(y0), float(np.sqrt(r[i])), float(np.sqrt(r[1 - i])), phi


def ellipse_foot(params, p: np.ndarray, start: np.ndarray | str | None = None) -> np.ndarray:
    """Eccentric angle of the ellipse point nearest each of ``p`` (n,). ``start`` replaces the
    grid search: angles (a warm start) or ``"fast"`` (the point's own eccentric angle)."""
    cx, cy, a, b, phi = params
    u, v = to_frame((cx, cy), phi, p)
    if start is None:
        grid = np.linspace(0.0, 2 * np.pi, _GRID, endpoint=False)
        d2 = (a * np.cos(grid) - u[:, None]) ** 2 + (b * np.sin(grid) - v[:, None]) ** 2
        best = grid[np.argmin(d2, 1)]
    elif isinstance(start, str):
        best = np.arctan2(a * v, b * u)
    else:
        best = np.asarray(start, np.float64)
    th = best.copy()
    h = 2 * np.pi / _GRID
    ab = b * b - a * a
    for _ in range(8):
        s, c = np.sin(th), np.cos(th)
        f = ab * s * c + u * a * s - v * b * c  # derivative of half the squared distance
        fp = ab * (c * c - s * s) + u * a * c + v * b * s
        # Newton where the distance is locally convex, a bounded downhill step elsewhere
        step = np.clip(np.where(fp > 0, -f / np.where(fp > 0, fp, 1.0), -np.sign(f) * h), -h, h)
        th = th + step
        if np.abs(step).max() < 1e-12:
            break

    def dist2(t):
        return (a * np.cos(t) - u) ** 2 + (b * np.sin(t) - v) ** 2

    return np.where(dist2(th) <= dist2(best), th, best)


def ellipse_xy(params, th: np.ndarray) -> np.ndarray:
    cx, cy, a, b, phi = params
    return from_frame((cx, cy), phi, a * np.cos(th), b * np.sin(th))


def ellipse_distance(params, points) -> np.ndarray:
    """(n,) orthogonal distance (px) from points (n, 2) to the ellipse ``(cx, cy, a, b, phi)``.

    Grid-seeded Newton on the eccentric angle: ~1e-9 px, points near the centre included.
    """
    p = as_points(points)
    return np.linalg.norm(ellipse_xy(params, ellipse_foot(params, p)) - p, axis=1)


def _parabola_cost(q: np.ndarray, phis: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """For each trial ``phi``: the least-squares ``(c0, c1, c2)`` in units of ``scale`` and the
    summed squared first-order orthogonal residual (vertical residual / sqrt(1 + slope^2))."""
    c, s = np.cos(phis)[:, None], np.sin(phis)[:, None]
    xs = (q[:, 0] * c + q[:, 1] * s) / scale
    ys = (-q[:, 0] * s + q[:, 1] * c) / scale
    vand = np.stack([np.ones_like(xs), xs, xs * xs], -1)
    vt = vand.transpose(0, 2, 1)
    # the ridge keeps a frame with no x' spread solvable; its cost is set to inf below
    coef = np.linalg.solve(vt @ vand + 1e-12 * np.eye(3), vt @ ys[..., None])
    r = ys - (vand @ coef)[..., 0]
    slope = coef[:, 1] + 2.0 * coef[:, 2] * xs
    # capping the slope keeps a frame in which the data stand nearly vertical from passing a
    # needle-sharp parabola through them at a spuriously low first-order cost
    cost = (r * r / (1.0 + np.minimum(slope * slope, 100.0))).sum(1)
    cost[xs.max(1) - xs.min(1) < 1e-6] = np.inf
    coef = coef[..., 0]
    return cost, coef


def fit_parabola(points, *, precise: bool = True, phi_hint: float | None = None) -> np.ndarray | None:
    """Least-squares parabola (lines being its ``c2 = 0`` case) in any orientation.

    ``phi`` minimises the first-order orthogonal residual (vertical residual / sqrt(1 + slope^2)):
    the chord, PCA direction, axis of an algebraic conic fit and a coarse grid seed a 1-D search by
    parabolic interpolation; ``(c0, c1, c2)`` are the least-squares coefficients at that ``phi``.

    Parameters
    ----------
    points : (n, 2) float array
        Points in pixels, in order of travel.
    precise : bool
        Refine ``phi`` to ~1e-10 rad; False stops near 1e-4 rad (enough to test a tolerance).
    phi_hint : float, optional
        A rotation known to be close (a fit to most of the same points): it replaces the grid,
        PCA and conic seeds and narrows the first search step.

    Returns
    -------
    (6,) float64 or None
        ``(ox, oy, phi, c0, c1, c2)``: origin at the centroid (px), ``phi`` in (-pi, pi] chosen so
        that travel (first to last point) runs along +x', ``c0`` px, ``c1`` unitless, ``c2`` 1/px.
        None for fewer than 3 points or points with no spatial extent.
    """
    p = as_points(points)
    if len(p) < 3 or not np.all(np.isfinite(p)):
        return None
    o = p.mean(0)
    q = p - o
    scale = float(np.sqrt((q * q).sum(1).mean()))
    if not scale > 1e-9:
        return None
    chord = p[-1] - p[0]
    seeds = [np.arctan2(chord[1], chord[0])] if np.hypot(*chord) > 1e-9 * scale else []
    if phi_hint is not None:
        seeds.append(phi_hint)
        h = 0.01
    else:
        seeds.extend(np.linspace(0.0, np.pi, 6, endpoint=False))
        _, evecs = np.linalg.eigh(q.T @ q)
        seeds.append(np.arctan2(evecs[1, 1], evecs[0, 1]))
        if len(p) >= 5:
            # for a parabola the quadratic part of the conic is c2 d d^T, d the x' direction
            x, y = (q / scale).T
            design = np.stack([x * x, x * y, y * y, x, y, np.ones_like(x)], 1)
            k = np.linalg.svd(design, full_matrices=False)[2][-1]
            lam, vec = np.linalg.eigh(np.array([[k[0], k[1] / 2], [k[1] / 2, k[2]]]))
            i = int(np.argmax(np.abs(lam)))
            seeds.append(np.arctan2(vec[1, i], vec[0, i]))
        h = np.pi / 12
    phis = np.asarray(seeds, np.float64)
    cost, coefs = _parabola_cost(q, phis, scale)
    k = int(np.argmin(cost))
    best, best_cost, coef = float(phis[k]), float(cost[k]), coefs[k]
    if not np.isfinite(best_cost):
        return None
    centre, stop = best, 1e-10 if precise else 5e-3
    while h >= stop and best_cost > 0:
        trial = centre + h * np.array([-1.0, -0.5, 0.0, 0.5, 1.0])
        cost, coefs = _parabola_cost(q, trial, scale)
        k = int(np.argmin(cost))
        if cost[k] < best_cost:
            best, best_cost, coef = float(trial[k]), float(cost[k]), coefs[k]
        # next centre: the vertex of the quadratic through the lowest sample and its neighbours
        m = min(max(k, 1), 3)
        curv = cost[m - 1] + cost[m + 1] - 2.0 * cost[m]
        centre = best
        if np.isfinite(curv) and curv > 0:
            centre = float(trial[m] + 0.25 * h * (cost[m - 1] - cost[m + 1]) / curv)
        h /= 10.0
    if centre != best:
        cost, coefs = _parabola_cost(q, np.array([centre]), scale)
        if cost[0] < best_cost:
            best, coef = centre, coefs[0]
    c0, c1, c2 = coef[0] * scale, coef[1], coef[2] / scale
    if chord @ np.array([np.cos(best), np.sin(best)]) < 0:
        best, c0, c2 = best + np.pi, -c0, -c2  # x' and y' both flip sign
    best = float(np.angle(np.exp(1j * best)))
    return np.array([o[0], o[1], best, c0, c1, c2])


def parabola_foot(params, p: np.ndarray) -> np.ndarray:
    """Frame abscissa x' of the parabola point nearest each of ``p`` (n,)."""
    ox, oy, phi, c0, c1, c2 = params
    u, v = to_frame((ox, oy), phi, p)
    # stationary points of the squared distance: 2c2^2 x^3 + 3c1c2 x^2 + (1 + c1^2 + 2c2(c0 - v)) x
    # + c1(c0 - v) - u = 0; the foot on the tangent line at c2 = 0 is always a candidate
    cands = [(u - c1 * (c0 - v)) / (1.0 + c1 * c1)]
    if abs(c2) > 1e-14:
        xv = -c1 / (2.0 * c2)
        k = c0 - c1 * c1 / (4.0 * c2)
        pp = (1.0 + 2.0 * c2 * (k - v)) / (2.0 * c2 * c2)
        qq = -(u - xv) / (2.0 * c2 * c2)
        disc = (qq / 2.0) ** 2 + (pp / 3.0) ** 3
        with np.errstate(invalid="ignore", divide="ignore"):
            # one real root: Cardano with the larger cube root first (no cancellation)
            big = -np.where(qq >= 0, 1.0, -1.0) * np.cbrt(np.abs(qq) / 2.0 + np.sqrt(np.maximum(disc, 0.0)))
            one = np.where(big != 0, big - pp / (3.0 * np.where(big != 0, big, 1.0)), 0.0)
            # three real roots: trigonometric form
            r = np.sqrt(np.maximum(-pp / 3.0, 0.0))
            arg = np.clip(np.where(r > 0, (-qq / 2.0) / np.where(r > 0, r, 1.0) ** 3, 0.0), -1.0, 1.0)
            ang = np.arccos(arg) / 3.0
        for j in range(3):
            cands.append(np.where(disc > 0, one, 2.0 * r * np.cos(ang - 2.0 * np.pi * j / 3.0)) + xv)
    x = np.stack(cands, 1)
    uu, vv = u[:, None], v[:, None]
    for _ in range(2):  # polish: the vertex-centred roots lose digits when c2 is small
        y = c0 + c1 * x + c2 * x * x
        sl = c1 + 2.0 * c2 * x
        f = (x - uu) + (y - vv) * sl
        fp = 1.0 + sl * sl + 2.0 * c2 * (y - vv)
        x = np.where(np.abs(fp) > 1e-12, x - f / np.where(np.abs(fp) > 1e-12, fp, 1.0), x)
    d2 = (x - uu) ** 2 + (c0 + c1 * x + c2 * x * x - vv) ** 2
    return x[np.arange(len(x)), np.argmin(d2, 1)]


def parabola_xy(params, x: np.ndarray) -> np.ndarray:
    ox, oy, phi, c0, c1, c2 = params
    return from_frame((ox, oy), phi, x, c0 + c1 * x + c2 * x * x)


def parabola_distance(params, points) -> np.ndarray:
    """(n,) orthogonal distance (px) from points (n, 2) to the parabola ``(ox, oy, phi, c0, c1, c2)``.

    All real roots of the foot-point cubic in closed form, Newton-polished: ~1e-9 px.
    """
    p = as_points(points)
    return np.linalg.norm(parabola_xy(params, parabola_foot(params, p)) - p, axis=1)
