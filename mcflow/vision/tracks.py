"""What the tracker produces: one :class:`FeatureTrack` per feature."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .lcat import apply, lcat_matrix


@dataclass(frozen=True)
class FeatureTrack:
    """A tracked feature over a whole clip of ``T`` frames.

    Coordinates: *compensated* means the pixel grid of the camera reference
    frame (``camera.homographies[t]`` maps frame t -> reference); *image* means
    frame t's own pixels.

    Attributes
    ----------
    name : str
    frame : int
        The frame ``F`` the user outlined the feature in.
    contour_ref : (N, 2) float32
        The (shrink-wrapped) outline at frame F, compensated coordinates.
    lcat : (T, 4) float64
        (s, theta, u, v) per frame: ``lcat_matrix(*lcat[t])`` maps frame-F compensated points
        to frame-t compensated points (identity at F). Interpolated where occluded.
    confidence : (T,) float64
        ``L_t = exp(-lambda E_t)`` in [0, 1] (1 at F).
    error : (T,) float64
        ``E_t`` of Eq. (2) (mean squared hue/saturation difference) at the final estimate.
    occluded : (T,) bool
        ``L_t < threshold``: the LCAT there is interpolated between the unoccluded neighbours.
    lost : (T,) bool
        The feature had left the image and was not yet found again, or an occlusion no seen frame
        closes had drifted off it (:func:`mcflow.vision.interpolate.unbracketed_lost`): its LCAT
        there is the tracker's last guess, and nothing is drawn for it (no cell, no cue). Never
        also occluded.
        All False when not given.
    """

    name: str
    frame: int
    contour_ref: np.ndarray
    lcat: np.ndarray
    confidence: np.ndarray
    error: np.ndarray
    occluded: np.ndarray
    lost: np.ndarray | None = field(default=None)

    def __post_init__(self):
        lost = np.zeros(len(self.lcat), bool) if self.lost is None else np.asarray(self.lost, bool)
        if lost.shape != (len(self.lcat),):
            raise ValueError(f"lost must be ({len(self.lcat)},), got {lost.shape}")
        object.__setattr__(self, "lost", lost)

    def __len__(self) -> int:
        return len(self.lcat)

    def matrix(self, t: int) -> np.ndarray:
        """(3, 3) LCAT of frame t."""
        return lcat_matrix(*self.lcat[t])

    def lcat_at(self, tau) -> np.ndarray:
        """``(s, theta, u, v)`` at (possibly fractional) frames ``tau``, interpolated linearly
        between frames and clamped to the track: (4,) for a number, (n, 4) for n of them."""
        at = np.asarray(tau, np.float64)
        frames = np.arange(len(self), dtype=np.float64)
        return np.stack([np.interp(at, frames, self.lcat[:, k]) for k in range(4)], -1)

    def contour(self, t: int, homography: np.ndarray | None = None) -> np.ndarray:
        """(N, 2) contour at frame t: compensated, or image coordinates of frame t when the
        frame's ``homography`` (frame t -> reference) is given."""
        c = apply(self.matrix(t), self.contour_ref)
        if homography is not None:
            c = apply(np.linalg.inv(homography), c)
        return c.astype(np.float32)

    def centroid_at(self, t: int, homography: np.ndarray | None = None) -> np.ndarray:
        """(2,) area centroid at frame t: compensated, or in frame t's image pixels when the
        frame's ``homography`` (frame t -> reference) is given."""
        c = apply(self.matrix(t), polygon_centroid(self.contour_ref)[None])
        if homography is not None:
            c = apply(np.linalg.inv(homography), c)
        return c[0]

    def centroid_ref(self) -> np.ndarray:
        """(T, 2) area centroid per frame, compensated coordinates."""
        return np.stack([self.centroid_at(t) for t in range(len(self))])

    def centroid(self, homographies: np.ndarray, frames: range | None = None) -> np.ndarray:
        """(len(frames), 2) area centroid in image coordinates of each frame (all frames by default)."""
        ts = range(len(self)) if frames is None else frames
        return np.stack([self.centroid_at(t, homographies[t]) for t in ts]).reshape(-1, 2)


def polygon_centroid(poly: np.ndarray) -> np.ndarray:
    """(2,) area centroid of a simple polygon (N, 2); the vertex mean if its area is ~0."""
    p = np.asarray(poly, np.float64)
    x, y = p[:, 0], p[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cross = x * y1 - x1 * y
    a = cross.sum() / 2.0
    if abs(a) < 1e-9:
        return p.mean(axis=0)
    return np.array([((x + x1) * cross).sum() / (6 * a), ((y + y1) * cross).sum() / (6 * a)])


@dataclass(frozen=True)
class TrackSet:
    """Every tracked feature of a clip, with the camera and the occlusion evidence.

    ``evidence`` lists ``(occluder, occluded, count)``: how often feature
    ``occluder`` was seen hiding feature ``occluded`` (Sec. 3.2), from which the ``depth`` node
    derives the depth order. ``parents`` maps each feature outlined as a part to its parent
    (:mod:`mcflow.vision.parts`).
    """

    fps: float
    width: int
    height: int
    homographies: np.ndarray
    features: dict[str, FeatureTrack]
    evidence: tuple[tuple[str, str, int], ...] = ()
    parents: dict[str, str] = field(default_factory=dict)

    @property
    def frames(self) -> int:
        return int(len(self.homographies))

    def to_json(self) -> dict:
        """The export schema of ``mcflow export GRAPH track``."""
        feats = {}
        for name, ft in self.features.items():
            cen = ft.centroid(self.homographies)
            feats[name] = {"parent": self.parents.get(name), "frames": [
                {"t": t, "cx": float(cen[t, 0]), "cy": float(cen[t, 1]), "s": float(ft.lcat[t, 0]),
                 "theta": float(ft.lcat[t, 1]), "u": float(ft.lcat[t, 2]), "v": float(ft.lcat[t, 3]),
                 "occluded": bool(ft.occluded[t]), "lost": bool(ft.lost[t]),
                 "confidence": float(ft.confidence[t])}
                for t in range(len(ft))]}
        return {"fps": float(self.fps), "frames": self.frames, "width": int(self.width),
                "height": int(self.height), "features": feats,
                "camera": [h.tolist() for h in np.asarray(self.homographies, np.float64)]}
