"""Benchmark: squash and stretch on the real ping-pong clip (issue 12's "Done when").

``graphs/bounce.yaml`` on ``../shared/data/pingpong_bounce`` outlined by its frame-12 mask, the
analysis run for real (camera, tracking, collisions). For every collision found, on the frame the
collision falls in, the table gives how squashed the deformed outline is (its extent along the
collision plane over its extent along the normal, against the same ratio of the tracked outline)
and how far its lowest point lies from the plane (px, frame pixels); then, over the frames at
least 1.5 frames from any collision, how stretched the ball is along its motion (the deformed
outline's extent along the velocity over the one across it, relative to the tracked outline's:
1 is no stretch).

    python bench/deform_clip.py [--cache DIR] [--out bench/results/deform_clip.json]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import trackbench as tb  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CLIP = ROOT.parent / "shared" / "data" / "pingpong_bounce"


def _extent_ratio(pts: np.ndarray, along: np.ndarray) -> float:
    across = np.array([-along[1], along[0]])
    return float(np.ptp(pts @ along) / max(np.ptp(pts @ across), 1e-9))


def run(cache: Path) -> dict:
    from mcflow import load_graph
    from mcflow.cues.deform import frame_mapping, motions_of
    from mcflow.cues.options import DeformStyle
    from mcflow.engine.run import Runner
    from mcflow.engine.store import Store
    from mcflow.vision.lcat import apply

    sets = [f"source.path={CLIP / 'frames'}", f"track.outlines={CLIP / 'masks' / '00012.png'}",
            "track.names=[ball]", "track.frame=12"]
    graph = load_graph(ROOT / "graphs" / "bounce.yaml", sets)
    runner = Runner(graph, Store(cache))
    runner.run(["track", "collisions"])
    tracks, found = runner.value("track"), runner.value("collisions")
    ft = tracks.features["ball"]
    motion = motions_of(tracks, found)["ball"]
    style = DeformStyle.from_section(graph.style["deform"])
    rows = []
    for c in found.features["ball"]:
        t = int(round(c.t))
        hom = tracks.homographies[t]
        outline = ft.contour(t, hom).astype(np.float64)
        moved = frame_mapping(ft, hom, t, motion, style)
        out = outline if moved is None else moved(outline)
        # the plane in frame t's pixels: through the contact point, with the collision's normal
        n = np.asarray(c.normal, np.float64)
        contact = np.array([c.x, c.y]) - c.impact * n
        foot = apply(np.linalg.inv(hom), np.stack([contact, contact + n]))
        normal = (foot[1] - foot[0]) / np.hypot(*(foot[1] - foot[0]))
        plane = np.array([normal[1], -normal[0]])
        rows.append({"t": round(float(c.t), 2), "frame": t,
                     "squash": _extent_ratio(out, plane) / _extent_ratio(outline, plane),
                     "edge_to_plane_px": float(np.min((out - foot[0]) @ normal))})
    instants = np.array([c.t for c in found.features["ball"]])
    stretch = []
    for t in range(len(ft)):
        if len(instants) and np.min(np.abs(instants - t)) < 1.5:
            continue
        hom = tracks.homographies[t]
        v = ft.centroid_at(min(t + 1, len(ft) - 1), hom) - ft.centroid_at(max(t - 1, 0), hom)
        moved = frame_mapping(ft, hom, t, motion, style)
        if np.hypot(*v) < 1.0 or moved is None:
            continue
        outline = ft.contour(t, hom).astype(np.float64)
        v = v / np.hypot(*v)
        stretch.append(_extent_ratio(moved(outline), v) / _extent_ratio(outline, v))
    return {"clip": CLIP.name, "collisions": rows, "flight_frames": len(stretch),
            "flight_stretch_median": float(np.median(stretch)) if stretch else None,
            "flight_stretch_p90": float(np.percentile(stretch, 90)) if stretch else None}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cache", default=None, help="a cache folder to keep the analysis in (default: a temporary one)")
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "results" / "deform_clip.json"))
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        res = run(Path(args.cache) if args.cache else Path(tmp) / "cache")
    print(f"{'collision t':>11}  {'frame':>5}  {'squash (plane/normal, x tracked)':>32}  {'lowest point to plane px':>24}")
    for r in res["collisions"]:
        print(f"{r['t']:>11.2f}  {r['frame']:>5}  {r['squash']:>32.2f}  {r['edge_to_plane_px']:>24.2f}")
    sq = [r["squash"] for r in res["collisions"]]
    gap = [abs(r["edge_to_plane_px"]) for r in res["collisions"]]
    if sq:
        print(f"{len(sq)} collisions: squash min {min(sq):.2f}, median {np.median(sq):.2f}; "
              f"lowest point to plane at most {max(gap):.2f} px")
    if res["flight_stretch_median"] is not None:
        print(f"in flight ({res['flight_frames']} frames >= 1.5 frames from a collision): stretch median "
              f"{res['flight_stretch_median']:.2f}, 90th percentile {res['flight_stretch_p90']:.2f}")
    print(f"wrote {tb.write_json(Path(args.out), res)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
