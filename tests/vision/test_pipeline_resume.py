"""track_clip keeps each finished feature, so a run killed half-way resumes with the same tracks."""

from __future__ import annotations

import numpy as np
import pytest

from mcflow.synth import make_scene
from mcflow.vision import pipeline
from mcflow.vision.camera import estimate_camera
from tests.vision.sources import Source


class Parts:
    """A checkpoint store in memory; ``die_after`` puts raise a kill after storing."""

    def __init__(self, die_after: int | None = None):
        self.saved: dict = {}
        self.die_after = die_after

    def get(self, name, default=None):
        return self.saved.get(name, default)

    def put(self, name, value):
        self.saved[name] = value
        if self.die_after is not None and len(self.saved) >= self.die_after:
            raise KeyboardInterrupt


def test_a_killed_track_resumes_with_the_features_it_finished(monkeypatch):
    sc = make_scene("crossing", width=192, height=108, frames=16, seed=2, camera="pan")
    hom = estimate_camera(Source(sc)).homographies
    whole = pipeline.track_clip(Source(sc), hom, dict(sc.outlines), 0)

    tracked = []
    real = pipeline.track_features
    monkeypatch.setattr(pipeline, "track_features", lambda *a, **k: tracked.append(list(a[2])) or real(*a, **k))
    parts = Parts(die_after=1)
    with pytest.raises(KeyboardInterrupt):
        pipeline.track_clip(Source(sc), hom, dict(sc.outlines), 0, checkpoint=parts)
    first = list(sc.outlines)[0]
    assert tracked == [[first]] and list(parts.saved) == [f"feature {first}"]
    parts.die_after = None
    tracked.clear()
    resumed = pipeline.track_clip(Source(sc), hom, dict(sc.outlines), 0, checkpoint=parts)
    assert tracked == [[n] for n in list(sc.outlines)[1:]], "only the unfinished features are tracked"
    assert list(resumed.features) == list(whole.features)
    for name in whole.features:
        a, b = whole.features[name], resumed.features[name]
        assert np.array_equal(a.lcat, b.lcat) and np.array_equal(a.confidence, b.confidence)
    assert resumed.evidence == whole.evidence
