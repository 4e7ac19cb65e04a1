"""The kinds of value the ops pass along wires (checked when a graph loads, :class:`mcflow.op.Kind`).

Markers only: the values themselves are the pure packages' types (named in each docstring).
"""

from __future__ import annotations

from ..op import Frames, Kind


class SynthFrames(Frames):
    """Frames of a synthetic scene, which knows its own ground truth (``synthetic``)."""

    label = "synthetic frames"


class Camera(Kind):
    """Per-frame homographies to the reference frame (``camera``: :class:`mcflow.vision.camera.CameraResult`)."""

    label = "camera motion"


class Tracks(Kind):
    """Tracked features and their occlusion evidence (``track``: :class:`mcflow.vision.tracks.TrackSet`)."""

    label = "tracks"


class DepthCodes(Kind):
    """The features' depth order (``depth``: :class:`mcflow.depth.model.DepthOrder`)."""

    label = "depth codes"


class Trails(Kind):
    """Correspondence trails (``trails``: :class:`mcflow.cues.model.TrailSet`)."""

    label = "trails"


class Sections(Kind):
    """Smooth sections (``sections``: :class:`mcflow.cues.model.SectionSet`)."""

    label = "smooth sections"


class Selection(Kind):
    """The sections the H-filter chose (``select``: :class:`mcflow.cues.model.Selection`)."""

    label = "chosen sections"


class Truth(Kind):
    """A synthetic scene's ground truth (``synthetic_truth``)."""

    label = "ground truth"


class Occlusion(Kind):
    """What stands in front of each feature, and the occlusion buffer (``occlusion``:
    :class:`mcflow.vision.occlusion_buffer.OcclusionSet`)."""

    label = "occlusion buffer"


class Collisions(Kind):
    """Each feature's collisions: instant, point, plane normal, impact parameter (``collisions``:
    :class:`mcflow.vision.collisions.CollisionSet`)."""

    label = "collisions"
