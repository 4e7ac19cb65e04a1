"""The linear conformal affine transform (LCAT) of the paper's Eq. (1).

``M(s, theta, u, v) = T(u, v) R(theta) S(s)``: a uniform scale, then a
rotation, then a translation, as a homogeneous 3x3 matrix.  It is exactly the
4-DOF family ``cv2.estimateAffinePartial2D`` estimates.
"""

from __future__ import annotations

import numpy as np


def lcat_matrix(s: float, theta: float, u: float, v: float) -> np.ndarray:
    """Eq. (1): the 3x3 matrix of an LCAT, ``M(s, theta, u, v) = T(u, v) R(theta) S(s)``.

    Parameters
    ----------
    s : float
        Uniform scale (> 0).
    theta : float
        Rotation in radians (counter-clockwise in x-right/y-down pixel axes means clockwise on screen).
    u, v : float
        Translation in pixels.

    Returns
    -------
    (3, 3) float64 ``T(u, v) @ R(theta) @ S(s)``.
    """
    c, sn = np.cos(theta) * s, np.sin(theta) * s
    return np.array([[c, -sn, u], [sn, c, v], [0.0, 0.0, 1.0]])


def lcat_params(m: np.ndarray) -> tuple[float, float, float, float]:
    """(s, theta, u, v) of a 2x3 or 3x3 similarity matrix (the inverse of :func:`lcat_matrix`)."""
    a, b = float(m[0, 0]), float(m[1, 0])
    return float(np.hypot(a, b)), float(np.arctan2(b, a)), float(m[0, 2]), float(m[1, 2])


def apply(m: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Apply a 3x3 matrix (LCAT or homography) to (N, 2) points; returns (N, 2) float64."""
    p = np.asarray(pts, np.float64).reshape(-1, 2)
    h = p @ m[:2, :2].T + m[:2, 2]
    if m.shape[0] == 3:
        a, b, c = float(m[2, 0]), float(m[2, 1]), float(m[2, 2])
        if a != 0.0 or b != 0.0 or c != 1.0:  # a projective homography (plain floats: this is hot)
            h = h / (p @ m[2, :2] + m[2, 2])[:, None]
    return h


def to_centered(params, center) -> np.ndarray:
    """(log s, theta, cx, cy) of an LCAT, with the translation taken about ``center``.

    The same transform as ``lcat_matrix(*params)``, written as ``x -> c' + s R (x - c)`` with
    ``c`` the reference ``center`` (2,) and ``c' = M c`` its image: the translation is then the
    motion of the feature's own centre, decoupled from the rotation (the form the tracker filters
    and interpolates). Accepts (4,) or (T, 4) ``params``; returns float64 of the same shape.
    """
    p = np.asarray(params, np.float64)
    s, th, u, v = np.moveaxis(p, -1, 0)
    cx, cy = float(center[0]), float(center[1])
    c, sn = np.cos(th) * s, np.sin(th) * s
    return np.stack([np.log(s), th, c * cx - sn * cy + u, sn * cx + c * cy + v], axis=-1)


def from_centered(q, center) -> np.ndarray:
    """Inverse of :func:`to_centered`: (s, theta, u, v) from (log s, theta, cx, cy) about ``center``."""
    q = np.asarray(q, np.float64)
    ls, th, tx, ty = np.moveaxis(q, -1, 0)
    s = np.exp(ls)
    cx, cy = float(center[0]), float(center[1])
    c, sn = np.cos(th) * s, np.sin(th) * s
    return np.stack([s, th, tx - (c * cx - sn * cy), ty - (sn * cx + c * cy)], axis=-1)
