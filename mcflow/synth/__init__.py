"""Synthetic scenes with exact ground truth: the demo's default input and the tests' reference.

``make_scene(kind, ...)`` returns a :class:`Scene` whose frames are rendered on demand and whose
:class:`Truth` gives centroids, LCATs, camera homographies, visibility, depth codes and collision
instants. Pure numpy/OpenCV.
"""

from .scene import CAMERAS, SCENE_KINDS, Scene, make_scene
from .truth import Truth

__all__ = ["CAMERAS", "SCENE_KINDS", "Scene", "Truth", "make_scene"]
