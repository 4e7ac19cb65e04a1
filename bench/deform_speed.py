"""Benchmark: deformation on warp meshes at 1280x720 (issue 12).

On a synthetic ``crossing`` (2 features, panning camera) and a ``pendulum`` (its bob swinging on an
arc, where the squash bends) with the scenes' exact tracks, each frame's cells are cut out,
squashed and stretched along their paths (the ``squash`` preset, stronger: K = 0.8 from 1 px/frame)
on warp meshes of several vertex spacings, and composited over the plate
(``cut_cells`` + ``composite_cells`` with a warp). Per spacing the table gives the time per frame
(deform + composite, GL on whatever context this machine makes: llvmpipe without a GPU), the mesh
size, and how far the warped outline lies from the analytic one: the coverage that differs from
the matte of the deformed outline polygon, spread along its perimeter (px, mean over cells and
frames). The undeformed cell composite of the same frames is the baseline, in the same run. The
last column is what deforming each feature's cues with it adds (the render node's share): a
layer with a stroke along the feature's last 16 frames warped through the same map.

    python bench/deform_speed.py [--steps 2,4,8,16] [--frames 30] [--out bench/results/deform_speed.json]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import compose_speed as cs  # noqa: E402
import trackbench as tb  # noqa: E402


def _streak_layer(ft, hom, t: int) -> np.ndarray:
    """A premultiplied RGBA layer with a 6 px white stroke along the feature's centroid over its last
    16 frames (in frame t's pixels): the size of box a feature's streaks take."""
    layer = np.zeros((cs.H, cs.W, 4), np.uint8)
    inv = np.linalg.inv(hom)
    pts = np.array([ft.centroid_at(k) for k in range(max(t - 16, 0), t + 1)], np.float64)
    img = np.c_[pts, np.ones(len(pts))] @ inv.T
    img = np.round(img[:, :2] / img[:, 2:]).astype(np.int32)
    cv2.polylines(layer, [img], False, (200, 200, 200, 200), 6, cv2.LINE_AA)
    return layer


def run(kind: str, steps: list[float], frames: int) -> dict:
    from mcflow.cues.deform import FeatureMotion, frame_mapping
    from mcflow.cues.options import DeformStyle
    from mcflow.render.cells import composite_cells, cut_cells, matte
    from mcflow.render.warp import WarpMesh, grid

    from mcflow.synth import make_scene

    scene = make_scene(kind, width=cs.W, height=cs.H, frames=cs.BASE, camera="pan", seed=2)
    tracks = cs.truth_tracks(scene)
    style = DeformStyle("squash", 0.8, 1.0, 12.0, 1.5, 8.0, 1.0)
    motions = {n: FeatureMotion.of(ft) for n, ft in tracks.features.items()}
    ts = list(range(20, 20 + frames))
    data = {t: (scene.frame(t), scene.plate(t)) for t in ts}
    mesh = WarpMesh(cs.W, cs.H)
    rows = []
    try:
        base = []
        for t in ts:
            frame, plate = data[t]
            t0 = time.perf_counter()
            composite_cells(plate, cut_cells(frame, tracks, t), None, frame)
            base.append(time.perf_counter() - t0)
        rows.append({"mesh_step_px": None, "vertices": 0, "ms_per_frame": 1000 * float(np.median(base)),
                     "outline_error_px": 0.0})
        for step in steps:
            times, errors, verts = [], [], []
            for t in ts:
                frame, plate = data[t]
                hom = tracks.homographies[t]
                maps = {n: frame_mapping(ft, hom, t, motions[n], style) for n, ft in tracks.features.items()}
                warped = {}

                def warp(cell):
                    if maps[cell.feature] is None:
                        return cell.x0, cell.y0, cell.rgba
                    got = mesh.draw(cell.rgba, maps[cell.feature], origin=(cell.x0, cell.y0), step=step)
                    warped[cell.feature] = got
                    verts.append(len(grid(cell.rgba.shape[1], cell.rgba.shape[0], step)[0]))
                    return got

                t0 = time.perf_counter()
                composite_cells(plate, cut_cells(frame, tracks, t), None, frame, warp=warp)
                times.append(time.perf_counter() - t0)
                for name, ft in tracks.features.items():
                    got = warped.get(name)
                    if got is None or maps[name] is None:
                        continue
                    contour = ft.contour(t, hom).astype(np.float64)
                    dense = np.concatenate([np.linspace(a, b, 8, endpoint=False)
                                            for a, b in zip(contour, np.roll(contour, -1, axis=0))])
                    want = matte(maps[name](dense), (cs.W, cs.H))
                    if want is None:
                        continue
                    full_w = np.zeros((cs.H, cs.W), np.int32)
                    full_g = np.zeros((cs.H, cs.W), np.int32)
                    x0, y0, a = want
                    full_w[y0:y0 + a.shape[0], x0:x0 + a.shape[1]] = a
                    x0, y0, rgba = got
                    full_g[y0:y0 + rgba.shape[0], x0:x0 + rgba.shape[1]] = rgba[..., 3]
                    perimeter = cv2.arcLength(maps[name](dense).astype(np.float32), True)
                    errors.append(np.abs(full_g - full_w).sum() / 255.0 / perimeter)
            cue_times = []
            for t in ts:      # each feature's cues deformed with it: a streak along its last 16 frames
                hom = tracks.homographies[t]
                maps = {n: frame_mapping(ft, hom, t, motions[n], style) for n, ft in tracks.features.items()}
                layers = {n: _streak_layer(ft, hom, t) for n, ft in tracks.features.items()}
                t0 = time.perf_counter()
                for n, lay in layers.items():
                    if maps[n] is not None:
                        mesh.warp_layer(lay, maps[n], step=step)
                cue_times.append(time.perf_counter() - t0)
            rows.append({"mesh_step_px": step, "vertices": int(np.median(verts)),
                         "ms_per_frame": 1000 * float(np.median(times)), "outline_error_px": float(np.mean(errors)),
                         "cue_warp_ms_per_frame": 1000 * float(np.median(cue_times))})
    finally:
        mesh.release()
    return {"scene": kind, "size": [cs.W, cs.H], "features": len(tracks.features), "frames": frames, "rows": rows}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", default="2,4,8,16")
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "results" / "deform_speed.json"))
    args = ap.parse_args()
    res = [run(kind, [float(s) for s in args.steps.split(",")], args.frames) for kind in ("crossing", "pendulum")]
    print(f"{'scene':>9}  {'mesh step px':>12}  {'vertices/cell':>13}  {'ms/frame':>8}  {'outline error px':>16}"
          f"  {'cue warp ms/frame':>17}")
    for one in res:
        for r in one["rows"]:
            step = "no deform" if r["mesh_step_px"] is None else f"{r['mesh_step_px']:g}"
            cue = r.get("cue_warp_ms_per_frame")
            print(f"{one['scene']:>9}  {step:>12}  {r['vertices']:>13}  {r['ms_per_frame']:>8.1f}  "
                  f"{r['outline_error_px']:>16.3f}  {'-' if cue is None else f'{cue:.1f}':>17}")
    print(f"wrote {tb.write_json(Path(args.out), res)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
