"""Points projected onto a fitted conic, and the conic tabulated evenly by arc length between two
points (the ``G(s)`` of a smooth section, paper Sec. 4.1). Conventions as in :mod:`mcflow.cues.conics`."""

from __future__ import annotations

import numpy as np

from .conics import ellipse_foot, ellipse_xy, parabola_foot, parabola_xy, as_points, to_frame


def project(kind: str, params, points, *, fast: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Orthogonal distance of a sequence of points to a conic, where along it their feet lie and
    which way the curve heads there.

    Parameters
    ----------
    kind : {"ellipse", "parabola"}
        Which conic ``params`` describes (layouts as in :func:`curve_between`).
    params : float array
        The conic.
    points : (n, 2) float array
        Points in pixels, in order of travel (n >= 1).
    fast : bool
        Cheaper feet, right for points well inside the radius of curvature (testing a fit against
        a tolerance of a few px). Ellipse: Newton starts at the point's own eccentric angle, not a
        grid (farther out it can only overestimate). Parabola: first order, the foot on the tangent.

    Returns
    -------
    dist : (n,) float64
        Distance of each point to the curve, px.
    arc : (n,) float64
        Arc-length position of each point's foot along the curve, px, ``arc[0] = 0``, positive in
        the overall direction of travel (for an ellipse, that of the unwrapped foot angles;
        for a parabola, +x'). A decrease means the points move back along the curve.
    heading : (n,) float64
        Direction of the curve's tangent at each foot, rad, unwrapped along the sequence: its
        differences are how far the curve turns between consecutive feet.
    """
    p = as_points(points)
    if kind == "ellipse":
        a, b = params[2], params[3]
        th = ellipse_foot(params, p, "fast" if fast else None)
        dist = np.linalg.norm(ellipse_xy(params, th) - p, axis=1)
        th = np.unwrap(th)
        heading = np.unwrap(np.arctan2(b * np.cos(th), -a * np.sin(th))) + params[4]
        mid = 0.5 * (th[1:] + th[:-1])
        step = np.diff(th) * np.hypot(a * np.sin(mid), b * np.cos(mid))
        if th[-1] < th[0]:
            step = -step
    elif kind == "parabola":
        if fast:
            # first order: the foot on the tangent at the point's own abscissa
            ox, oy, phi, c0, c1, c2 = params
            u, v = to_frame((ox, oy), phi, p)
            r, m = v - (c0 + c1 * u + c2 * u * u), c1 + 2.0 * c2 * u
            x, dist = u + r * m / (1.0 + m * m), np.abs(r) / np.sqrt(1.0 + m * m)
        else:
            x = parabola_foot(params, p)
            dist = np.linalg.norm(parabola_xy(params, x) - p, axis=1)
        step = np.diff(x) * np.hypot(1.0, params[4] + params[5] * (x[1:] + x[:-1]))
        heading = params[2] + np.arctan(params[4] + 2.0 * params[5] * x)
    else:
        raise ValueError(f"unknown conic kind {kind!r}: expected 'ellipse' or 'parabola'")
    return dist, np.concatenate([[0.0], np.cumsum(step)]), heading


def curve_between(kind: str, params, first, last, samples: int = 64, *, through=None) -> np.ndarray:
    """``G(s)``: the fitted curve between the feet of two points, evenly spaced by arc length.

    Parameters
    ----------
    kind : {"ellipse", "parabola"}
        Which conic ``params`` describes.
    params : float array
        Ellipse ``(cx, cy, a, b, phi)`` or parabola ``(ox, oy, phi, c0, c1, c2)``.
    first, last : (2,) float array
        Points (px) whose nearest curve points start and end the tabulation.
    samples : int
        Number of samples K (>= 2).
    through : (m, 2) float array, optional
        The data points in order of travel: for an ellipse they decide which way round, and how
        far (their unwrapped foot angle; more than a turn is kept); without them the shorter arc.
        A parabola's arc is unique: ignored.

    Returns
    -------
    (K, 2) float64
        Curve points from the foot of ``first`` to the foot of ``last``, consecutive samples an equal
        arc length apart; all samples equal the foot when the two feet coincide.
    """
    samples = max(int(samples), 2)
    ends = as_points(np.stack([np.asarray(first, np.float64), np.asarray(last, np.float64)]))
    dense = 32 * samples + 1
    if kind == "ellipse":
        t0, t1 = ellipse_foot(params, ends)
        delta = t1 - t0
        if through is not None and len(as_points(through)) >= 2:
            total = np.diff(np.unwrap(ellipse_foot(params, as_points(through)))[[0, -1]])[0]
            delta += 2 * np.pi * np.round((total - delta) / (2 * np.pi))
        else:
            delta = (delta + np.pi) % (2 * np.pi) - np.pi
        par, evaluate = t0 + delta * np.linspace(0.0, 1.0, dense), ellipse_xy
    elif kind == "parabola":
        x0, x1 = parabola_foot(params, ends)
        par, evaluate = np.linspace(x0, x1, dense), parabola_xy
    else:
        raise ValueError(f"unknown conic kind {kind!r}: expected 'ellipse' or 'parabola'")
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(evaluate(params, par), axis=0), axis=1))])
    if cum[-1] <= 1e-12:
        return np.repeat(evaluate(params, par[:1]), samples, axis=0)
    return evaluate(params, np.interp(np.linspace(0.0, cum[-1], samples), cum, par))
