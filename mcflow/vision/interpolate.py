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
