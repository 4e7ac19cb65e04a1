"""Ground truth of a synthetic scene, and its plain-JSON form."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_PER_FEATURE_ARRAYS = ("center", "center_ref", "angle", "scale", "visible", "lcat")


@dataclass(frozen=True, eq=False)
class Truth:
    """Exact per-frame ground truth of a synthetic scene.

    Coordinates follow OpenCV: pixel ``(row i, column j)`` has its centre at ``(x, y) = (j, i)``.
    "Compensated" or "reference" coordinates are the image pixels of frame 0.

    Attributes
    ----------
    features : feature names; label ``k + 1`` in :meth:`Scene.mask` is ``features[k]``.
    center : (T, 2) float64 centroid of the (whole, unoccluded) feature in image pixels of frame t.
    center_ref : (T, 2) the same centroid in reference coordinates; ``center_ref = H_t center``.
    angle : (T,) radians, rotation relative to frame 0 in reference coordinates (positive turns
        +x towards +y, i.e. clockwise on screen).
    scale : (T,) uniform scale relative to frame 0 in reference coordinates.
    visible : (T,) fraction in [0, 1] of the feature's area that is visible in frame t (not
        hidden by a nearer feature or the post, and inside the image), from anti-aliased coverage.
    lcat : (T, 4) ``(s, theta, u, v)`` with ``M_t = T(u, v) R(theta) S(s)`` mapping frame-0
        reference points of the feature to its frame-t reference points.
    camera : (T, 3, 3) homographies mapping frame-t image pixels to reference pixels.
    bounces : sub-frame collision instants (in frames) per feature; empty for smooth motion.
    depth : depth code per feature, 0 nearest (paper Sec. 3.2).
    radius : feature size in reference pixels at frame 0 (disc radius, or half side of a box).
    gain : (T,) global luminance factor applied to frame t (1 without a lighting ramp).
    post : ``(x, half_width)`` of the static post in reference pixels (the vertical band
        ``|x_ref - x| <= half_width``, in front of every feature), or None without one.
    """

    features: tuple[str, ...]
    center: dict[str, np.ndarray]
    center_ref: dict[str, np.ndarray]
    angle: dict[str, np.ndarray]
    scale: dict[str, np.ndarray]
    visible: dict[str, np.ndarray]
    lcat: dict[str, np.ndarray]
    camera: np.ndarray
    bounces: dict[str, tuple[float, ...]]
    depth: dict[str, int]
    radius: dict[str, float]
    gain: np.ndarray
    post: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        # Truth is shared by every caller of a scene: make its arrays read-only.
        for name in _PER_FEATURE_ARRAYS:
            for arr in getattr(self, name).values():
                arr.flags.writeable = False
        self.camera.flags.writeable = False
        self.gain.flags.writeable = False

    def to_json(self) -> dict:
        """Plain dict of lists, numbers and strings (``json.dumps``-able)."""
        out: dict = {"features": list(self.features)}
        for name in _PER_FEATURE_ARRAYS:
            out[name] = {k: v.tolist() for k, v in getattr(self, name).items()}
        out["camera"] = self.camera.tolist()
        out["bounces"] = {k: [float(b) for b in v] for k, v in self.bounces.items()}
        out["depth"] = {k: int(v) for k, v in self.depth.items()}
        out["radius"] = {k: float(v) for k, v in self.radius.items()}
        out["gain"] = self.gain.tolist()
        out["post"] = None if self.post is None else [float(v) for v in self.post]
        return out

    @classmethod
    def from_json(cls, data: dict) -> Truth:
        """Inverse of :meth:`to_json`."""
        kw: dict = {"features": tuple(data["features"])}
        for name in _PER_FEATURE_ARRAYS:
            kw[name] = {k: np.asarray(v, np.float64) for k, v in data[name].items()}
        kw["camera"] = np.asarray(data["camera"], np.float64)
        kw["bounces"] = {k: tuple(float(b) for b in v) for k, v in data["bounces"].items()}
        kw["depth"] = {k: int(v) for k, v in data["depth"].items()}
        kw["radius"] = {k: float(v) for k, v in data["radius"].items()}
        kw["gain"] = np.asarray(data["gain"], np.float64)
        post = data.get("post")
        kw["post"] = None if post is None else (float(post[0]), float(post[1]))
        return cls(**kw)
