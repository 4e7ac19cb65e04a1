"""Collisions (paper Sec. 4.2, Fig. 6): where a feature's centroid path stops being predictable.

A collision is a point of the centroid trajectory that a second-order motion model cannot predict:
the velocity jumps (a C1 discontinuity, a bounce), where a pendulum's turn at the end of its swing
only reverses direction smoothly (G1, the acceleration continuous) and is predicted well.

The model is the tracker's own constant-acceleration Kalman filter (:class:`mcflow.vision.kalman.LcatKalman`,
its translation rows) run forwards over the compensated centroid. A frame is unpredicted where the
innovation's normalised square exceeds :data:`CHI2` (2 degrees of freedom, p = 0.001). It is a
collision when the old model fails on the next frame as well (a tracking glitch is one frame off,
then back on the old path); the filter then restarts from there, keeping its acceleration (gravity
goes on through a bounce). The filter's noise comes from the path itself: the spread of its third
differences (a robust estimate, recomputed once without the collisions found), so a smooth path's
own jerk and the tracker's jitter set what counts as unpredictable, on any footage.

Each collision is then refined: the frames before it and after it are fitted with a quadratic
each (the split moved by up to a frame where that fits better), and the true instant is where the
two extrapolated paths meet (the paper compensates for temporal sampling so). The ordinate is the
unit vector bisecting the reversed incoming and the outgoing directions (equal angles of incidence
and reflection), the plane is across it, and the impact parameter D is how far the feature's outline
reaches from its centroid along the negative ordinate (its support distance: what touches the plane).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .kalman import LcatKalman

CHI2 = 13.8155           # chi-square of 2 degrees of freedom at p = 0.001
_CHI2_MEDIAN = 1.3863     # its median (2 ln 2)
_SPAN = 8                # frames each side of a collision fitted to refine it
_MIN_NOISE = 0.05        # px: the noise never counts as less (a synthetic path is near exact)
_MIN_TURN = 0.25         # a collision changes the velocity by at least this share of the speed
_DIFFUSE = 1000.0        # px/frame (and per frame squared): the spread of an unknown velocity


@dataclass(frozen=True)
class Collision:
    """One collision of a feature, in compensated (camera reference) pixels.

    ``t`` is the sub-frame instant (frames), ``(x, y)`` the centroid then, ``normal`` the unit
    ordinate (pointing away from the collision plane, into the side the feature comes from and
    goes back to), ``impact`` the impact parameter D (px), ``v_in`` and ``v_out`` the centroid
    velocity (px/frame) just before and just after.
    """

    t: float
    x: float
    y: float
    normal: tuple[float, float]
    impact: float
    v_in: tuple[float, float]
    v_out: tuple[float, float]


@dataclass(frozen=True)
class CollisionSet:
    """The collisions of every tracked feature (``features``: name -> tuple of :class:`Collision`),
    with the camera (``homographies``: frame pixels -> reference) to report them in each frame's
    own pixels, and the centroid noise (px) each feature's detection assumed (``noise``)."""

    homographies: np.ndarray
    features: dict
    noise: dict

    def to_json(self) -> dict:
        """The export schema: ``{"features": {NAME: [{"t", "x", "y", "normal", "impact"}, ...]}}`` in
        the original image pixels of frame ``round(t)``."""
        hom = np.asarray(self.homographies, np.float64)
        out = {}
        for name, cols in self.features.items():
            rows = []
            for c in cols:
                k = int(np.clip(round(c.t), 0, len(hom) - 1))
                to_image = np.linalg.inv(hom[k])
                centre = np.array([c.x, c.y])
                reach = centre - c.impact * np.asarray(c.normal)          # the touching point
                p, q = _apply(to_image, np.stack([centre, reach]))
                n = p - q
                d = float(np.hypot(*n))
                rows.append({"t": float(c.t), "x": float(p[0]), "y": float(p[1]),
                             "normal": [float(n[0] / d), float(n[1] / d)] if d > 0 else list(c.normal),
                             "impact": d})
            out[name] = rows
        return {"features": out}


def _apply(m: np.ndarray, pts: np.ndarray) -> np.ndarray:
    q = np.c_[pts, np.ones(len(pts))] @ m.T
    return q[:, :2] / q[:, 2:]


def path_noise(points: np.ndarray, valid: np.ndarray, skip: tuple[int, ...] = ()) -> float:
    """A robust spread (px) of the path's third differences, as the measurement noise it would be
    if all of it were noise: 1.4826 MAD / sqrt(20) over runs of four valid frames, per axis
    (pooled). A run that straddles a frame in ``skip`` (collisions found) is left out."""
    p = np.asarray(points, np.float64)
    ok = np.asarray(valid, bool) & np.all(np.isfinite(p), axis=1)
    if len(p) < 4:
        return _MIN_NOISE
    d3 = p[3:] - 3 * p[2:-1] + 3 * p[1:-2] - p[:-3]
    run = ok[3:] & ok[2:-1] & ok[1:-2] & ok[:-3]
    for b in skip:
        run[max(b - 3, 0):b + 1] = False          # d3[i] spans frames i .. i+3
    vals = d3[run].ravel()
    if len(vals) < 4:
        return _MIN_NOISE
    mad = float(np.median(np.abs(vals - np.median(vals))))
    return max(1.4826 * mad / np.sqrt(20.0), _MIN_NOISE)


def _filter(z: np.ndarray, noise: float, jerk: float, acc: np.ndarray | None = None) -> LcatKalman:
    """The tracker's constant-acceleration filter, its translation rows on the centroid (the other
    two rows idle), started at ``z`` with an unknown velocity (and ``acc``, when known)."""
    kf = LcatKalman(np.array([0.0, 0.0, z[0], z[1]]), jerk_std=np.array([1.0, 1.0, jerk, jerk]),
                    meas_std=np.array([1.0, 1.0, noise, noise]), gamma=0.0)
    kf.P[2:, 1, 1], kf.P[2:, 2, 2] = _DIFFUSE ** 2, _DIFFUSE ** 2     # velocity and acceleration unknown
    if acc is not None:
        kf.x[2:, 2], kf.P[2:, 2, 2] = acc
    return kf


def _nis(kf: LcatKalman, z: np.ndarray, noise: float) -> float:
    """Normalised innovation squared of ``z`` against the filter's current prediction."""
    s = kf.P[2:, 0, 0] + noise ** 2
    e = z - kf.x[2:, 0]
    return float(np.sum(e * e / s))


def _run(p: np.ndarray, ok: np.ndarray, noise: float, jerk: float) -> tuple[list[int], list[float]]:
    """The collision frames of one forward run of the filter, and the normalised innovations of
    the frames it predicted (collisions left out)."""
    out: list[int] = []
    nis: list[float] = []
    kf, seen = None, 0
    accs: list = []          # the acceleration (and its variance) after each frame
    for t in range(len(p)):
        if kf is not None:
            accs.append((kf.x[2:, 2].copy(), kf.P[2:, 2, 2].copy()))
        if not ok[t]:
            if kf is not None:
                kf.predict()
            continue
        if kf is None:
            kf, seen = _filter(p[t], noise, jerk), 1
            continue
        kf.predict()
        e = _nis(kf, p[t], noise)
        if seen >= 2 and e > CHI2:
            if t + 1 < len(p) and ok[t + 1]:
                old = _filter(np.zeros(2), noise, jerk)
                old.x, old.P = kf.x.copy(), kf.P.copy()
                old.predict()
                if _nis(old, p[t + 1], noise) <= CHI2:
                    continue             # one frame off the path, then back on it: a glitch, not used
            out.append(t)
            # the acceleration goes on through a collision (gravity does); taken from before the
            # frames that may already have been past it, its spread grown by the jerk since
            back = accs[-min(3, seen)]
            kf, seen = _filter(p[t], noise, jerk, acc=(back[0], back[1] + 9.0 * jerk ** 2)), 1
            continue
        if seen >= 2:
            nis.append(e)
        kf.update(np.array([0.0, 0.0, p[t, 0], p[t, 1]]))
        seen += 1
    return out, nis


def unpredicted(points: np.ndarray, valid: np.ndarray, noise: float) -> list[int]:
    """The frames where a collision has just happened: the first frame the running second-order
    model fails to predict, when it fails the frame after too (module docstring).

    The model's jerk is the smallest (from ``noise / 30`` up, by factors of 3) whose innovations
    are those of a consistent filter (their median at most 1.25 times that of chi-square with 2
    degrees of freedom): a smooth path's own changes of acceleration are predicted, and no more.
    """
    p = np.asarray(points, np.float64)
    ok = np.asarray(valid, bool) & np.all(np.isfinite(p), axis=1)
    found: list[int] = []
    for jerk in noise * 3.0 ** np.arange(-3, 5):
        found, nis = _run(p, ok, noise, float(jerk))
        if not nis or float(np.median(nis)) <= 1.25 * _CHI2_MEDIAN:
            break
    return found


def _fit(ts: np.ndarray, pts: np.ndarray, origin: float):
    """Per-axis quadratic and its sum of squares."""
    deg = 2
    coef = np.polyfit(ts - origin, pts, deg)               # (deg+1, 2)
    res = pts - np.stack([np.polyval(coef[:, a], ts - origin) for a in range(2)], axis=1)
    return coef, float(np.sum(res * res))


def refine(points: np.ndarray, valid: np.ndarray, b: int, lo: int, hi: int) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, float] | None:
    """The instant, centroid and velocities before and after of the collision found at frame ``b``,
    from quadratics fitted to the valid frames in ``[lo, b)`` and ``[b, hi)`` (the split moved by
    up to a frame where that fits better), meeting where they come closest around the split.

    Returns ``(t, point, v_in, v_out, spread)``, or None where either side has fewer than three
    frames (a second-order path needs three; two would take the tracker's error at the collision
    for it). ``spread`` is the variance of ``v_out - v_in`` per axis that unit noise on every
    frame gives the two fits.
    """
    p = np.asarray(points, np.float64)
    ok = np.asarray(valid, bool) & np.all(np.isfinite(p), axis=1)
    best = None
    for split in (b, b - 1, b + 1):
        before = [k for k in range(max(lo, split - _SPAN), split) if ok[k]]
        after = [k for k in range(split, min(hi, split + _SPAN)) if ok[k]]
        if len(before) < 3 or len(after) < 3:
            if split == b:
                return None      # too near the clip's end (or another collision) to tell
            continue
        tb, ta = np.array(before, np.float64), np.array(after, np.float64)
        cin, ein = _fit(tb, p[before], split)
        cout, eout = _fit(ta, p[after], split)
        cost = (ein + eout) / (len(before) + len(after))
        if best is None or cost < best[0] - 1e-9:
            best = (cost, split, before[-1], cin, cout, tb - split, ta - split)
    if best is None:
        return None
    _, split, last, cin, cout, xb, xa = best
    taus = np.linspace(last - split, 0.0, 201)             # between the last frame before and the split

    def at(c, x):
        return np.stack([np.polyval(c[:, a], x) for a in range(2)], axis=-1)

    def rate(c, x):
        return np.array([np.polyval(np.polyder(c[:, a]), x) for a in range(2)])

    gap = np.linalg.norm(at(cin, taus) - at(cout, taus), axis=1)
    tau = float(taus[int(np.argmin(gap))])
    point = 0.5 * (at(cin, np.array([tau]))[0] + at(cout, np.array([tau]))[0])

    def rate_variance(x):
        a = np.stack([x * x, x, np.ones_like(x)], axis=1)
        g = np.array([2 * tau, 1.0, 0.0])
        return float(g @ np.linalg.solve(a.T @ a, g))

    return split + tau, point, rate(cin, tau), rate(cout, tau), rate_variance(xb) + rate_variance(xa)


def one_path(points: np.ndarray, valid: np.ndarray, lo: int, hi: int, b: int, noise: float) -> bool:
    """Whether one second-order path explains the valid frames of ``[lo, hi)`` within
    :data:`_SPAN` of frame ``b`` as well as the noise allows (their residual at most the chi-square
    quantile at p = 0.001): then nothing collided at ``b``."""
    from scipy.stats import chi2

    p = np.asarray(points, np.float64)
    ok = np.asarray(valid, bool) & np.all(np.isfinite(p), axis=1)
    ks = [k for k in range(max(lo, b - _SPAN), min(hi, b + _SPAN)) if ok[k]]
    if len(ks) < 5:
        return False
    _, sse = _fit(np.array(ks, np.float64), p[ks], float(b))
    return sse <= noise ** 2 * float(chi2.ppf(0.999, 2 * (len(ks) - 3)))


def ordinate(v_in: np.ndarray, v_out: np.ndarray) -> np.ndarray:
    """The unit vector bisecting the reversed incoming and the outgoing directions (the normal of
    the collision plane, on the feature's side); the reversed incoming direction when the feature
    stops dead or goes straight back, the outgoing one when it came from rest."""
    a, b = np.hypot(*v_in), np.hypot(*v_out)
    if a < 1e-9 and b < 1e-9:
        return np.array([0.0, -1.0])
    if a < 1e-9:
        return np.asarray(v_out, np.float64) / b
    back = -np.asarray(v_in, np.float64) / a
    if b < 1e-9:
        return back
    n = back + np.asarray(v_out, np.float64) / b
    m = np.hypot(*n)
    return back if m < 1e-6 else n / m


def impact_parameter(contour: np.ndarray, centroid: np.ndarray, normal: np.ndarray) -> float:
    """How far the outline reaches from its centroid along ``-normal`` (its support distance)."""
    c = np.asarray(contour, np.float64)
    return float(max(np.max((c - np.asarray(centroid, np.float64)) @ -np.asarray(normal, np.float64)), 0.0))


def feature_collisions(track, min_turn: float = _MIN_TURN) -> tuple[tuple[Collision, ...], float]:
    """The collisions of one :class:`mcflow.vision.tracks.FeatureTrack` (compensated pixels), and
    the centroid noise (px) the detection assumed.

    A collision is kept only where the velocity jumps by more than the noise explains (at p = 0.001,
    from the two fits' spread: :func:`refine`) and by more than
    ``min_turn`` of the speed (a bounce reverses it; a tracker that corrects itself over a frame or
    two bends a fast path a little); the weakest of the others is dropped and its neighbours refined
    again without it, until all that are left are kept.
    """
    from .tracks import polygon_centroid

    n = len(track)
    points = np.stack([track.centroid_at(t) for t in range(n)]) if n else np.zeros((0, 2))
    valid = ~np.asarray(track.occluded, bool) & ~np.asarray(track.lost, bool)
    noise = path_noise(points, valid)
    found = unpredicted(points, valid, noise)
    if found:
        noise = path_noise(points, valid, tuple(found))
        found = unpredicted(points, valid, noise)
    while True:
        kept, score = [], []
        for i, b in enumerate(found):
            lo, hi = found[i - 1] if i else 0, found[i + 1] if i + 1 < len(found) else n
            got = refine(points, valid, b, lo, hi)
            kept.append((b, got))
            # (the frames at the collisions either side may be blurred or squashed: left out)
            if got is None or one_path(points, valid, lo + 1 if i else 0, hi - 1 if i + 1 < len(found) else n, b, noise):
                score.append(0.0)
                continue
            jump = float(np.hypot(*(got[3] - got[2])))
            need = max(np.sqrt(CHI2 * got[4]) * noise, min_turn * max(np.hypot(*got[2]), np.hypot(*got[3])))
            score.append(jump / max(need, 1e-12))
        if not score or min(score) > 1.0:
            break
        # The weakest goes (the later of equals: a tracker that lags a bounce bends the path again
        # a frame or two after it), and its neighbours are refined without it.
        del kept[len(score) - 1 - int(np.argmin(score[::-1]))]
        found = [b for b, _ in kept]
    cols = []
    for _, (t, point, v_in, v_out, _) in kept:
        normal = ordinate(v_in, v_out)
        outline = track.contour(int(np.clip(round(t), 0, n - 1))).astype(np.float64)
        centre = outline.mean(axis=0) if len(outline) < 3 else polygon_centroid(outline)
        cols.append(Collision(float(t), float(point[0]), float(point[1]), (float(normal[0]), float(normal[1])),
                              impact_parameter(outline, centre, normal),
                              (float(v_in[0]), float(v_in[1])), (float(v_out[0]), float(v_out[1]))))
    return tuple(cols), float(noise)


def collision_set(tracks, min_turn: float = _MIN_TURN) -> CollisionSet:
    """The collisions of every feature of a :class:`mcflow.vision.tracks.TrackSet`."""
    feats, noise = {}, {}
    for name, ft in tracks.features.items():
        feats[name], noise[name] = feature_collisions(ft, min_turn=min_turn)
    return CollisionSet(np.asarray(tracks.homographies, np.float64), feats, noise)
