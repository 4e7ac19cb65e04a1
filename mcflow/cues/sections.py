"""Smooth sections: the greedy piecewise-conic segmentation of correspondence trails (paper Sec. 4.1).

A section is grown forward from its first point while an ellipse or a parabola (lines included)
still describes the captured points within the tolerance and the motion is still fast enough; it
ends at the last point that fitted, and the next section starts at that same point. Positions are
compensated pixels, time is the integer frame index (point ``i`` of a trail is at ``t0 + i``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mcflow.cues.conics import fit_ellipse, fit_parabola
from mcflow.cues.curves import curve_between, project
from mcflow.cues.model import SectionSet, SmoothSection, Trail, TrailSet
from mcflow.cues.speed import chord_velocity

_DOF = {"parabola": 4, "ellipse": 5}
_TIE = 0.9  # the ellipse must beat the parabola's noise estimate by 10 % to be chosen
_MAX_TURN = np.radians(30)  # rad per frame: a sharper turn is a break in the motion, not a curve
_SPEED_REACH = 4.0  # tolerances: the shortest chord the slowness test measures a slow motion over


def _fast(points: np.ndarray, min_frames: int, min_speed: float, reach: float) -> np.ndarray:
    """Per point: is its speed >= ``min_speed``, measured over a chord centred on it of at least
    ``min_frames`` frames and, where the motion is slow, at least ``reach`` px (up to 8 frames either
    side, see :func:`mcflow.cues.speed.chord_velocity`)?

    A chord over several frames rather than per-frame steps: the jitter of a tracked point adds to
    every step length and would keep a stopped point looking as if it moved; and over too few
    frames of a slow motion it makes a moving point look stopped now and then, cutting one motion
    into many short sections.
    """
    vel = chord_velocity(points, reach, least=max(1, min_frames // 2), most=max(8, min_frames // 2))
    return np.hypot(vel[:, 0], vel[:, 1]) >= min_speed


def _passes(fit, tolerance: float) -> bool:
    """Within tolerance: RMS and worst distance; no point falls back along the curve by more than
    ``tolerance`` (a bounce can land a point right beside the incoming branch); and the curve never
    turns by more than ``_MAX_TURN`` between two frames (a thin ellipse can round a corner)."""
    _, dist, arc, heading = fit
    return bool(
        np.sqrt(np.mean(dist * dist)) <= tolerance
        and dist.max() <= 3.0 * tolerance
        and (arc - np.maximum.accumulate(arc)).min() >= -tolerance
        and np.abs(np.diff(heading)).max(initial=0.0) <= _MAX_TURN
    )


def _fit(kind: str, pts: np.ndarray, *, precise: bool, hint: float | None = None):
    """(params, distances, arc positions, headings) of one conic kind fitted to ``pts``, or None."""
    if kind == "ellipse":
        # five points always admit an exact conic: demand one spare point before trusting it
        params = fit_ellipse(pts, refine=precise) if len(pts) > _DOF["ellipse"] else None
    else:
        params = fit_parabola(pts, precise=precise, phi_hint=hint)
    return None if params is None else (params, *project(kind, params, pts, fast=not precise))


def _first_fit(kind: str, window: np.ndarray, hint: float | None, short: bool, tolerance: float):
    """The first fast fit of ``kind`` to ``window`` within tolerance, or None.

    A parabola starts from ``hint``; a hint from fewer points may be far off, so it searches afresh
    before giving up. A few near-collinear points also admit a needle-sharp least-squares
    parabola, which the turn test rejects: a ``short`` window gets one more try in the chord's frame.
    """
    hints: list[float | None] = [None]
    if kind == "parabola":
        hints = [hint, None] if hint is not None else [None]
        if short:
            chord = window[-1] - window[0]
            hints.append(float(np.arctan2(chord[1], chord[0])))
    for h in hints:
        fit = _fit(kind, window, precise=False, hint=h)
        if fit is not None and _passes(fit, tolerance):
            return fit
    return None


def _score(kind: str, dist: np.ndarray) -> float:
    """Noise estimate: RMS distance corrected for the conic's degrees of freedom."""
    spare = len(dist) - _DOF[kind]
    return float(np.sqrt(np.sum(dist * dist) / spare)) if spare > 0 else np.inf


def _choose(pts: np.ndarray, tolerance: float, grown: tuple[str, tuple]):
    """The model of a finished section: the kind with the lower noise estimate, the parabola kept on
    near ties (the ellipse must be 10 % better), among the fits within tolerance.

    ``grown`` is ``(kind, fast fit)``, the fit that let the section reach its last point. A precise
    refit replaces it when it too is within tolerance; when it is not (a refit without the growth's
    hint can land on another, worse minimum, e.g. a needle-thin ellipse whose two sides straddle
    jittery points and whose arc between the end points runs thousands of px round its tip), the
    grown fit stays, re-projected precisely. So every section's model passes the tests it was grown
    by, and its curve is as long as the motion it describes.
    """
    fits = {"parabola": _fit("parabola", pts, precise=True)}
    direct = _fit("ellipse", pts, precise=False)
    par_ok = fits["parabola"] is not None and _passes(fits["parabola"], tolerance)
    # refining the ellipse only lowers its residual a little: skip it when it cannot win
    if direct is not None and not (par_ok and _score("ellipse", direct[1]) >= _score("parabola", fits["parabola"][1])):
        fits["ellipse"] = _fit("ellipse", pts, precise=True)
    within = {kind: fit for kind, fit in fits.items() if fit is not None and _passes(fit, tolerance)}
    kind, fit = grown
    if kind not in within:
        within[kind] = (fit[0], *project(kind, fit[0], pts))
    best = None
    for kind, (params, dist, arc, _) in within.items():
        score = _score(kind, dist)
        if best is None or score < _TIE * best[0]:
            best = (score, kind, params, dist, arc)
    return best[1:]


def _section(trail: Trail, index: int, i: int, j: int, tolerance: float, samples: int,
             grown: tuple[str, tuple]) -> SmoothSection:
    pts = np.asarray(trail.points[i : j + 1], np.float64)
    kind, params, dist, arc = _choose(pts, tolerance, grown)
    curve = curve_between(kind, params, pts[0], pts[-1], samples, through=pts)
    # each point's foot, as a fraction of the way along G; from the feet themselves rather than
    # the nearest polyline vertex, so an ellipse travelled more than once round stays in order
    s = np.maximum.accumulate(arc / arc[-1] if arc[-1] > 1e-12 else np.zeros(len(pts)))
    span = s[-1] - s[0]
    s = (s - s[0]) / span if span > 1e-12 else np.linspace(0.0, 1.0, len(pts))
    s[0], s[-1] = 0.0, 1.0
    return SmoothSection(
        feature=trail.feature,
        trail=index,
        kind=kind,
        params=np.asarray(params, np.float64),
        t0=trail.t0 + i,
        t1=trail.t0 + j,
        points=pts,
        curve=curve,
        s=s,
        curvature=np.asarray(trail.curvature[i : j + 1], np.float64),
        hull_dist=np.asarray(trail.hull_dist[i : j + 1], np.float64),
        residual=float(np.sqrt(np.mean(dist * dist))),
    )


def smooth_sections(
    trail: Trail,
    trail_index: int,
    *,
    tolerance: float = 1.0,
    min_speed: float = 0.5,
    min_frames: int = 4,
    samples: int = 64,
) -> list[SmoothSection]:
    """Segment one correspondence trail into smooth sections, greedily from its start.

    A section starting at point ``i`` captures points forward while (a) an ellipse or a parabola
    fits them: RMS orthogonal distance <= ``tolerance``, no point beyond ``3 * tolerance``, no
    point falling back along the curve by more than ``tolerance`` (a bounce can put a point right
    beside the incoming branch) and no turn of the curve sharper than 30 degrees per frame; and
    (b) every captured point moves at >= ``min_speed`` (mean speed over the ``min_frames`` frames
    centred on it: our reading of the paper's "average velocity falls too low", local so that a
    section ends where the motion dies rather than long after). It ends at the last point that
    fitted; the next section starts at that same point. A start that cannot capture
    ``min_frames + 1`` points is skipped one point forward. The end is found by probing as far as
    the previous section reached, galloping (doubling steps) and bisecting back, so a trail costs
    O(sections * log n) fits.

    Parameters
    ----------
    trail : Trail
        Points (compensated px), one per frame from ``trail.t0``.
    trail_index : int
        Index of ``trail`` in its :class:`TrailSet`, recorded in each section.
    tolerance : float
        Fit tolerance, px (> 0).
    min_speed : float
        Slowest motion a section may contain, px per frame.
    min_frames : int
        Shortest section, frames (>= 2; a section has at least ``min_frames + 1`` points).
    samples : int
        Samples K of each section's tabulated ``G(s)``.

    Returns
    -------
    list of SmoothSection
        In time order; consecutive sections of one stretch share their break point. The model is
        the better-fitting conic (the parabola on ties within 10 %); ``s`` is ``g(t)``: the
        arc-length fraction along ``G`` of each point's nearest curve point, made non-decreasing
        and rescaled to [0, 1].
    """
    if not tolerance > 0:
        raise ValueError(f"tolerance must be > 0 px, got {tolerance}")
    if int(min_frames) < 2:
        raise ValueError(f"min_frames must be >= 2, got {min_frames}")
    min_frames = int(min_frames)
    pts = np.asarray(trail.points, np.float64).reshape(-1, 2)
    n = len(pts)
    slow = np.concatenate([[0], np.cumsum(~_fast(pts, min_frames, min_speed, _SPEED_REACH * tolerance))])

    order = ["parabola", "ellipse"]
    hint: dict[int, float] = {}  # section start -> phi of its last parabola that fitted
    grown: dict[tuple[int, int], tuple[str, tuple]] = {}  # (start, end) -> the fit that passed

    def ok(i: int, j: int) -> bool:
        if slow[j + 1] - slow[i] > 0:
            return False
        window = pts[i : j + 1]
        for kind in list(order):
            fit = _first_fit(kind, window, hint.get(i), len(window) <= 3 * min_frames, tolerance)
            if fit is not None:
                grown[i, j] = (kind, fit)
                if kind == "parabola":
                    hint[i] = float(fit[0][2])
                # neighbouring windows are usually the same kind of motion: try this kind first
                order.remove(kind)
                order.insert(0, kind)
                return True
        return False

    out: list[SmoothSection] = []
    i, guess = 0, 0
    while i + min_frames < n:
        # probe first as far as the previous section reached: consecutive sections of one motion
        # tend to be alike, and a good guess saves most of the gallop
        probe = min(i + guess, n - 1)
        good, bad, step = i + min_frames, None, max(min_frames, guess)
        if probe > good and ok(i, probe):
            good = probe
        elif not ok(i, good):
            i += 1
            continue
        elif probe > good:
            bad = probe
        while bad is None and good < n - 1:
            j = min(good + step, n - 1)
            if ok(i, j):
                good, step = j, 2 * step
            else:
                bad = j
                break
        while bad is not None and bad - good > 1:
            mid = (good + bad) // 2
            good, bad = (mid, bad) if ok(i, mid) else (good, mid)
        out.append(_section(trail, trail_index, i, good, tolerance, samples, grown[i, good]))
        grown.clear()
        i, guess = good, good - i
    return out


def segment_trails(
    trails: TrailSet,
    *,
    tolerance: float = 1.0,
    min_speed: float = 0.5,
    min_frames: int = 3,
    samples: int = 64,
    progress=None,
    fanout=None,
) -> SectionSet:
    """Smooth sections of every trail of a clip (see :func:`smooth_sections` for the parameters).

    ``progress``: optional ``progress(total) -> bar`` with ``bar.update(n)`` and ``bar.close()``,
    advanced once per trail.  ``fanout``: optional ``fanout(jobs) -> sections_of(trails, job) per
    job, in order`` run elsewhere (on workers), jobs of :data:`FANOUT_TRAILS` trails; the result is the same.

    Returns
    -------
    SectionSet
        All sections, trail by trail in :class:`TrailSet` order and in time order within a trail;
        ``frames`` is copied from ``trails``.
    """
    sections: list[SmoothSection] = []
    n = len(trails.trails)
    if fanout is not None and n > FANOUT_TRAILS:
        jobs = [SectionJob(k, min(n, k + FANOUT_TRAILS), tolerance, min_speed, min_frames, samples)
                for k in range(0, n, FANOUT_TRAILS)]
        for part in fanout(jobs):
            sections.extend(part)
        return SectionSet(frames=trails.frames, sections=tuple(sections))
    bar = progress(len(trails.trails)) if progress is not None else None
    for k, trail in enumerate(trails.trails):
        sections.extend(
            smooth_sections(
                trail, k, tolerance=tolerance, min_speed=min_speed, min_frames=min_frames, samples=samples
            )
        )
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return SectionSet(frames=trails.frames, sections=tuple(sections))


FANOUT_TRAILS = 32   # trails per task where sections are found on workers


@dataclass(frozen=True)
class SectionJob:
    """Trails ``start`` to ``stop`` of a clip, and the parameters of :func:`smooth_sections`."""

    start: int
    stop: int
    tolerance: float
    min_speed: float
    min_frames: int
    samples: int


def sections_of(trails: TrailSet, job: SectionJob) -> list[SmoothSection]:
    """The sections of trails ``job.start`` to ``job.stop`` (one job of :func:`segment_trails`)."""
    out: list[SmoothSection] = []
    for k in range(job.start, job.stop):
        out.extend(smooth_sections(trails.trails[k], k, tolerance=job.tolerance, min_speed=job.min_speed,
                                   min_frames=job.min_frames, samples=job.samples))
    return out
