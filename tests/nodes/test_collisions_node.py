"""The `collisions` node end to end (paper Sec. 4.2, Fig. 6): `mcflow export graphs/track.yaml
collisions` on synthetic bounces tracked for real (known instants and floor), a synthetic pendulum,
and the real ping-pong and pendulum clips of ``../shared/data``."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from mcflow.cli import main

REPO = Path(__file__).resolve().parents[2]
TRACK = REPO / "graphs" / "track.yaml"
DATA = REPO.parent / "shared" / "data"
KEYS = {"t", "x", "y", "normal", "impact"}


def _export(workdir: Path, *sets: str) -> dict:
    args = [a for s in sets for a in ("--set", s)]
    assert main(["export", str(TRACK), "collisions", *args, "-o", "c.json"]) == 0
    js = json.loads((workdir / "c.json").read_text())
    assert set(js) == {"features"}
    for rows in js["features"].values():
        for row in rows:
            assert set(row) == KEYS and len(row["normal"]) == 2
            assert np.hypot(*row["normal"]) == pytest.approx(1.0)
    return js["features"]


@pytest.mark.slow
@pytest.mark.parametrize("seed, camera", [(7, "pan"), (8, "panzoom")])
def test_synthetic_bounces_are_found_within_a_frame_with_the_floor_normal(workdir, seed, camera):
    frames = 90
    assert main(["synth", "bounce", "-o", "b.mp4", "--outlines", "o.json", "--truth", "truth.json",
                 "--frames", str(frames), "--size", "640x360", "--camera", camera, "--seed", str(seed)]) == 0
    found = _export(workdir, "source.path=b.mp4", "track.outlines=o.json")["ball"]
    truth = json.loads((workdir / "truth.json").read_text())
    bounces = np.asarray(truth["bounces"]["ball"])
    cam = np.asarray(truth["camera"])            # frame pixels -> reference
    radius = float(np.asarray(truth["radius"]["ball"]).ravel()[0])
    ts = np.array([c["t"] for c in found])
    # every bounce with three frames after it in the clip; nothing where the ball did not bounce
    tellable = [b for b in bounces if b <= frames - 4]
    assert len(tellable) >= 4
    for b in tellable:
        k = int(np.argmin(np.abs(ts - b)))
        assert abs(ts[k] - b) <= 1.0, f"bounce {b:.2f}: nearest collision {ts[k]:.2f}"
        c = found[k]
        # the floor's normal (-y in the reference) seen in frame round(t)'s pixels
        j = np.linalg.inv(cam[int(round(c["t"]))])[:2, :2]
        up = j @ np.array([0.0, -1.0])
        up /= np.hypot(*up)
        angle = np.degrees(np.arccos(np.clip(np.dot(up, c["normal"]), -1, 1)))
        assert angle <= 10.0, f"bounce {b:.2f}: normal {c['normal']} is {angle:.1f} deg off the floor's"
        scale = np.sqrt(abs(np.linalg.det(j)))
        assert c["impact"] == pytest.approx(radius * scale, rel=0.1)
    assert all(np.min(np.abs(bounces - t)) <= 1.0 for t in ts), (ts, bounces)


@pytest.mark.slow
def test_a_synthetic_pendulum_has_no_collision(workdir):
    assert main(["synth", "pendulum", "-o", "p.mp4", "--outlines", "o.json", "--frames", "150",
                 "--size", "640x360", "--camera", "pan", "--seed", "6"]) == 0
    assert _export(workdir, "source.path=p.mp4", "track.outlines=o.json") == {"bob": []}


def _real(workdir: Path, clip: str, frame: int, fps: float) -> list:
    d = DATA / clip
    return _export(workdir, f"source.path={d / 'frames'}", f"source.fps={fps}",
                   f"track.outlines={d / 'masks' / f'{frame:05d}.png'}", "track.names=[obj]",
                   f"track.frame={frame}")["obj"]


@pytest.mark.slow
def test_the_ping_pong_bounces_are_found_and_nothing_in_flight(workdir):
    found = _real(workdir, "pingpong_bounce", 12, 30)
    with open(DATA / "pingpong_bounce" / "events.csv") as f:
        events = [(int(r["frame"]), r["event"]) for r in csv.DictReader(f)]
    ts = np.array([c["t"] for c in found])
    for frame, kind in events:
        if kind == "bounce":
            assert np.min(np.abs(ts - frame)) <= 1.0, f"the bounce at {frame} is not found ({np.round(ts, 1)})"
    # in flight between the listed contacts nothing else collides (after the last one listed the
    # ball keeps hopping by less than the events' 8 px, then leaves the picture)
    last = max(f for f, _ in events)
    marked = np.array([f for f, _ in events])
    extra = [t for t in ts if t <= last + 1 and np.min(np.abs(marked - t)) > 1.0]
    assert extra == [], f"collisions in flight at {extra}"
    for c in found:
        if c["t"] <= last + 1:
            assert c["normal"][1] < -0.95, "the table's normal is up the picture"


@pytest.mark.slow
def test_the_real_pendulum_never_collides(workdir):
    assert _real(workdir, "pendulum_swing", 0, 59.94) == []
