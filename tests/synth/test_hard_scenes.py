"""The scenes that are hard to track (issue 13): their truth says what they promise, and the
rendered pixels agree with it."""

from __future__ import annotations

import numpy as np
import pytest

from mcflow.synth import make_scene


def _mask_centroid(scene, t: int, name: str):
    lab = scene.mask(t)
    ys, xs = np.nonzero(lab == scene.truth.features.index(name) + 1)
    return None if len(xs) == 0 else np.array([xs.mean(), ys.mean()])


@pytest.mark.parametrize("seed", [0, 3, 11])
def test_twins_look_alike_and_cross_one_in_front_of_the_other(seed):
    scene = make_scene("twins", width=480, height=270, frames=60, seed=seed)
    truth = scene.truth
    assert len(truth.features) >= 4
    assert truth.depth["twin_a"] < truth.depth["twin_b"]
    # the same look: at frame 0 both are unturned, and their pixels hold the same colours
    img, lab = scene.frame(0), scene.mask(0)
    mean = {n: img[lab == truth.features.index(n) + 1].mean(axis=0) for n in truth.features}
    assert np.abs(mean["twin_a"] - mean["twin_b"]).max() < 3.0
    assert np.abs(mean["twin_a"] - mean["ball"]).max() > 20.0
    assert truth.radius["twin_a"] == truth.radius["twin_b"]
    # they cross: the front twin hides most of the back one at some frame, and they swap sides
    assert truth.visible["twin_b"].min() < 0.5 and truth.visible["twin_a"].min() == 1.0
    ca, cb = truth.center["twin_a"], truth.center["twin_b"]
    assert (ca[0, 0] - cb[0, 0]) * (ca[-1, 0] - cb[-1, 0]) < 0
    # the rendered masks agree with the truth where a feature is fully seen
    for t in (0, 59):
        for name in truth.features:
            if truth.visible[name][t] > 0.999:
                got = _mask_centroid(scene, t, name)
                assert np.hypot(*(got - truth.center[name][t])) < 0.5, (name, t)


@pytest.mark.parametrize("seed", [0, 4])
def test_grow_makes_a_box_three_times_larger_while_it_turns(seed):
    scene = make_scene("grow", width=480, height=270, frames=60, seed=seed)
    truth = scene.truth
    s, th = truth.scale["box"], truth.angle["box"]
    assert s[0] == pytest.approx(1.0) and s[-1] == pytest.approx(3.0)
    assert np.all(np.diff(s) > 0) and abs(th[-1]) > 1.0
    area = [int((scene.mask(t) == truth.features.index("box") + 1).sum()) for t in (0, 59)]
    assert area[1] / area[0] == pytest.approx(9.0, rel=0.08)      # three times the size: nine the area
    assert truth.visible["box"].min() == 1.0 and truth.visible["ball"].min() < 0.5   # the ball passes behind


@pytest.mark.parametrize("seed", [0, 7])
def test_exit_takes_the_ball_out_of_the_frame_and_back(seed):
    scene = make_scene("exit", width=480, height=270, frames=60, seed=seed)
    truth = scene.truth
    v = truth.visible["ball"]
    gone = np.flatnonzero(v == 0.0)
    assert len(gone) >= 10, "the ball is out of the frame for a while"
    assert np.all(np.diff(gone) == 1), "in one stretch"
    assert v[: gone[0] - 3].min() == 1.0 and v[gone[-1] + 4:].min() == 1.0, "fully in view before and after"
    assert np.all(truth.center["ball"][gone, 0] > scene.width), "out past the right edge"
    for t in gone:
        assert _mask_centroid(scene, int(t), "ball") is None
    assert truth.visible["box"].min() == 1.0
