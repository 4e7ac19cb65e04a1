"""The vision stage end to end for one clip: outlines -> tracks -> occlusion evidence (the depth order
from that evidence is the ``depth`` node's, :mod:`mcflow.depth`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .claims import shared_claims
from .occlusion import occlusion_evidence
from .parts import check_parents, tracking_order
from .polygons import shrink_wrap as wrap
from .interpolate import occlude_more
from .tracker import track_features
from .tracks import TrackSet


KEPT_BYTES = 512 * 2**20    # decoded frames kept in memory while a clip is tracked
RETRACK = 3                 # frames of giving way to another feature's claim after which a feature is tracked again


class KeptFrames:
    """A frame source that keeps the frames it decodes (read-only), up to ``budget`` bytes: each
    feature is tracked in a pass of its own and the occlusion evidence in one more, and so the clip
    is decoded once, not once per pass (the frames past the budget are decoded again each pass)."""

    def __init__(self, frames, budget: int = KEPT_BYTES):
        self.frames, self.budget = frames, int(budget)
        self._kept: dict[int, np.ndarray] = {}
        self._bytes = 0

    def __len__(self) -> int:
        return len(self.frames)

    def get(self, t: int) -> np.ndarray:
        got = self._kept.get(t)
        if got is None:
            got = np.asarray(self.frames.get(t))
            if self._bytes + got.nbytes <= self.budget:
                got = got.copy()   # ours alone, so it can be made read-only without touching the source's
                got.flags.writeable = False
                self._kept[t] = got
                self._bytes += got.nbytes
        return got


@dataclass(frozen=True)
class FeatureJob:
    """One feature to track on its own, from its outline in frame ``frame`` (``carrier``: its parent's track)."""

    name: str
    outline: np.ndarray
    frame: int
    carrier: Any
    shrink_wrap: bool
    points: str
    threshold: float
    flow: bool


def track_feature(frames, homographies: np.ndarray, job: FeatureJob, progress=None) -> tuple[Any, dict | None]:
    """Track one feature (see :func:`track_clip`): its FeatureTrack, and the record a re-track resumes from."""
    frames = frames if isinstance(frames, KeptFrames) else KeptFrames(frames)
    first = frames.get(job.frame)
    poly = wrap(first, job.outline) if job.shrink_wrap else np.asarray(job.outline, np.float32)
    record: dict = {}
    carriers = {job.name: job.carrier} if job.carrier is not None else None
    track = track_features(frames, homographies, {job.name: poly}, job.frame, points=job.points,
                           threshold=job.threshold, progress=progress, carriers=carriers, record=record,
                           flow=job.flow)[job.name]
    return track, record.get(job.name)


def track_clip(frames, homographies: np.ndarray, outlines: dict[str, np.ndarray], frame: int = 0, *,
               fps: float = 30.0, shrink_wrap: bool = True, points: str = "harris", threshold: float = 0.5,
               progress=None, checkpoint=None, parents: dict[str, str] | None = None, flow: bool = False,
               fanout=None) -> TrackSet:
    """Track the outlined features through a clip and gather who occludes whom (Sec. 3.1-3.2).

    Parameters
    ----------
    frames
        A frame source: ``len(frames)``, ``frames.get(t) -> (H, W, 3) uint8 RGB``; streamed.
    homographies : (T, 3, 3) float64
        Frame t image pixels -> reference frame pixels (the ``camera`` output).
    outlines : dict
        Feature name -> (N, 2) polygon in image pixels of frame ``frame`` (rough user outlines).
    frame : int
        The frame the outlines are drawn in.
    shrink_wrap : bool
        Fit each polygon to its feature's edges first (GrabCut); off, the polygon is the feature.
    checkpoint : optional ``get(name)`` / ``put(name, value)`` store of finished parts
        Each feature is shrink-wrapped and tracked on its own (only a part's estimate depends on
        another's, its parent's finished track, so this gives the same tracks as tracking them
        together) and kept there once done: a run killed half-way resumes with the features
        it had finished.
    parents : ``{part: parent}`` (:mod:`.parts`): parents are tracked first, and carry their parts.
    flow : measure poorly matching features by the dense flow too (:func:`.tracker.track_features`).
    fanout : optional ``fanout(jobs) -> track_feature(...) per job, in order`` run elsewhere (on
        workers): the features that do not wait for a parent are tracked at once, each kept as it
        comes back; the results are the same.

    Returns
    -------
    TrackSet with the occlusion evidence. Where two features claim the same pixels, the one behind
    (or the less confident) gives way (:mod:`.claims`): if it does for :data:`RETRACK` frames or
    more it is tracked again, refused wherever it would take the other's pixels (so it coasts behind
    it, as a hidden feature does, instead of following it); what sharing is left is occluded.
    """
    frames = KeptFrames(frames)
    first = frames.get(frame)
    h, w = first.shape[:2]
    parents = check_parents(parents or {}, outlines)

    records: dict = {}   # each feature's frames as first tracked, to resume a re-track from

    def track_one(name, avoid):
        poly = wrap(first, outlines[name]) if shrink_wrap else np.asarray(outlines[name], np.float32)
        carrier = {name: feats[parents[name]]} if name in parents else None
        resume = {name: records[name]} if avoid and name in records else None
        return track_features(frames, homographies, {name: poly}, frame, points=points, threshold=threshold,
                              progress=progress, carriers=carrier, avoid=avoid,
                              record=None if avoid else records, resume=resume, flow=flow)[name]

    feats: dict = {}
    order = tracking_order(outlines, parents)
    while len(feats) < len(order):   # the features whose parents are tracked (all, but for parts), at once
        level = [n for n in order if n not in feats and (n not in parents or parents[n] in feats)]
        jobs = []
        for name in level:
            done = checkpoint.get(f"feature {name}") if checkpoint is not None else None
            if done is not None:
                feats[name] = done
            else:
                jobs.append(FeatureJob(name, np.asarray(outlines[name]), frame, feats.get(parents.get(name)),
                                       shrink_wrap, points, threshold, flow))
        ran = fanout(jobs) if fanout is not None and len(jobs) > 1 else \
            (track_feature(frames, homographies, job, progress) for job in jobs)   # each kept as it is done
        for job, (done, record) in zip(jobs, ran):
            if record is not None:
                records[job.name] = record
            if checkpoint is not None:
                checkpoint.put(f"feature {job.name}", done)
            feats[job.name] = done
    feats = {n: feats[n] for n in outlines}   # the user's order
    evidence = occlusion_evidence(frames, homographies, feats, progress=progress)
    to_whom: dict[str, set] = {}
    gave_way = shared_claims(feats, _in_front(evidence), parents, to_whom)
    retrack = [n for n in outlines if gave_way[n].sum() >= RETRACK]
    for name in retrack:   # it slid onto another's pixels: tracked again, kept off them
        feats[name] = track_one(name, {o: feats[o] for o in sorted(to_whom[name])})
    if retrack:
        evidence = occlusion_evidence(frames, homographies, feats, progress=progress)
        gave_way = shared_claims(feats, _in_front(evidence), parents)
    for name, more in gave_way.items():
        feats[name] = occlude_more(feats[name], more, feats[parents[name]] if name in parents else None)
    return TrackSet(fps=float(fps), width=int(w), height=int(h), homographies=np.asarray(homographies),
                    features=feats, evidence=tuple((a, b, int(n)) for (a, b), n in sorted(evidence.items())),
                    parents=dict(parents))


def _in_front(evidence: dict) -> set[tuple[str, str]]:
    """``(front, back)`` pairs: where the evidence says ``front`` hides ``back`` more often than the reverse."""
    return {(a, b) for (a, b), n in evidence.items() if n > evidence.get((b, a), 0)}
