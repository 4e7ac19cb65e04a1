"""The ground-truth paths of a synthetic scene, in the shape a tracker's output takes."""

from __future__ import annotations

from ..op import node
from .kinds import SynthFrames, Truth


@node()
def synthetic_truth(source: SynthFrames) -> Truth:
    """Ground-truth centroid path, visibility and radius per feature of a ``synthetic`` source (to export and compare)."""
    import numpy as np

    truth = source.scene().truth
    return {"features": {name: {"center": np.asarray(truth.center[name], np.float32),
                                "visible": np.asarray(truth.visible[name], np.float32),
                                "radius": float(truth.radius[name])}
                         for name in truth.features}}
