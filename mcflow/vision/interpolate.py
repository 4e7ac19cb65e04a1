"""Filling in the occluded frames of a track (paper Sec. 3.1: "interpolate the LCAT from unoccluded
neighbours"), for a feature on its own or for a part in its parent's frame (:mod:`.parts`)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .lcat import from_centered, to_centered
from .parts import absolute, parent_matrices, relative
from .tracks import FeatureTrack, polygon_centroid


def interpolate_occluded(q: np.ndarray, occluded: np.ndarray, lost: np.ndarray | None = None) -> np.ndarray:
    """Replace occluded rows of ``q`` (T, 4), linear between the nearest unoccluded rows on both
    sides; runs touching either end of the clip, or a ``lost`` frame (where no pose is known), are
    left as they are (the filter's coasting).

    Interpolate centred parameters (log s, theta unwrapped, centre x, y) so that the centre
    moves on a straight line and the scale geometrically.
    """
    q = np.array(q, np.float64)
    lost = np.zeros(len(q), bool) if lost is None else np.asarray(lost, bool)
    known = np.flatnonzero(~occluded & ~lost)
    if len(known) == 0:
        return q
    lost_before = np.concatenate([[0], np.cumsum(lost)])   # lost frames in [0, t)
    for t in np.flatnonzero(occluded & ~lost):
        j = np.searchsorted(known, t)
        if j == 0 or j == len(known):
            continue
        a, b = known[j - 1], known[j]
        if lost_before[b] > lost_before[a]:
            continue
        w = (t - a) / (b - a)
        q[t] = (1 - w) * q[a] + w * q[b]
    return q


def kept_measured(occluded: np.ndarray, measured: np.ndarray, shortest: int) -> np.ndarray:
    """The ``measured`` frames (an occluded pose measured from what is seen of the feature, see
    :mod:`.flowfit`) whose pose is kept rather than interpolated: those in occluded runs longer than
    ``shortest`` frames. Across a short gap the straight line between its ends is the better guess."""
    keep, measured = np.zeros(len(occluded), bool), np.asarray(measured, bool)
    for t, end in runs(occluded):
        if end - t + 1 > shortest:
            keep[t:end + 1] = measured[t:end + 1]
    return keep


def runs(mask: np.ndarray):
    """``(first, last)`` frame of every run of True in ``mask``, in order."""
    mask = np.asarray(mask, bool)
    t, n = 0, len(mask)
    while t < n:
        if not mask[t]:
            t += 1
            continue
        end = t
        while end + 1 < n and mask[end + 1]:
            end += 1
        yield t, end
        t = end + 1


def occlude_more(track: FeatureTrack, more: np.ndarray, carrier: FeatureTrack | None = None) -> FeatureTrack:
    """``track`` with the frames ``more`` occluded too, and its pose there interpolated afresh
    (relative to its parent's ``carrier`` track for a part)."""
    occ = track.occluded | (np.asarray(more, bool) & ~track.lost)
    occ[track.frame] = False
    if not (occ & ~track.occluded).any():
        return track
    center = polygon_centroid(track.contour_ref)
    q = to_centered(track.lcat, center)
    q[:, 1] = np.unwrap(q[:, 1])
    qi = interpolate_pose(q, occ, track.lost, center, None if carrier is None else carrier.lcat)
    return replace(track, lcat=from_centered(qi, center), occluded=occ)


def interpolate_pose(q: np.ndarray, occluded: np.ndarray, lost: np.ndarray, center,
                     parent_lcat: np.ndarray | None = None) -> np.ndarray:
    """:func:`interpolate_occluded` of centred poses ``q`` (about ``center``); for a part (its
    parent's ``parent_lcat`` given), in the parent's frame, so that it turns with the parent."""
    if parent_lcat is None:
        return interpolate_occluded(q, occluded, lost)
    mats = parent_matrices(parent_lcat)
    return absolute(interpolate_occluded(relative(q, center, mats), occluded, lost), center, mats, q)


def unbracketed_lost(occluded: np.ndarray, lost: np.ndarray, frame: int, keep: int,
                     off: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(occluded, lost)`` with the drifted tail of every occluded run that nothing brackets turned lost.

    An occluded run between two seen frames is interpolated; one that runs on to the end of the clip
    (or to the start, before the outline frame ``frame``) or into a lost frame has no pose after it,
    only the filter's coasting. Past its first ``keep`` frames (counted away from ``frame``), from
    the first frame where the outline is ``off`` the feature (its colours no longer there) to the
    run's far end, the coasting has drifted away: those frames are lost (nothing is drawn there)
    rather than occluded.
    """
    occ, lost, off = np.array(occluded, bool), np.array(lost, bool), np.asarray(off, bool)
    n = len(occ)
    for t, end in list(runs(occ)):
        if t > frame and (end + 1 == n or lost[end + 1]):      # after F, open towards the end
            hit = np.flatnonzero(off[t + keep:end + 1])
            if len(hit):
                a = t + keep + hit[0]
                occ[a:end + 1], lost[a:end + 1] = False, True
        elif end < frame and (t == 0 or lost[t - 1]):          # before F, open towards the start
            hit = np.flatnonzero(off[t:max(end + 1 - keep, t)][::-1])
            if len(hit):
                b = end - keep - hit[0]
                occ[t:b + 1], lost[t:b + 1] = False, True
    return occ, lost
