"""Benchmark: mcflow's tracker (camera + track + depth) vs OpenCV CSRT, against ground truth.

Synthetic scenes (camera pan/zoom, lighting ramp 0.3, noise sigma 2, H.264 at crf 18; the
outlines are the scenes' own frame-0 user polygons) and the six real clips of ``../shared/data``
(outline: the GT mask's largest contour dilated by 5 px and simplified to 20-40 points, at the
first fully visible frame). CSRT starts on the same polygon's bounding box at the same frame and
runs forward, and backward to frame 0 when the outline frame is later.

Per clip and feature: median/p95 centre error (px) vs GT centres on the frames that have GT
(mcflow: on the frames it does not flag ``lost``, where it reports no position), mean IoU (mcflow:
its contour's filled polygon vs the GT mask; CSRT: its box vs the GT box; both also as box vs box),
frames lost (centre error > max(20 px, GT box diagonal / 2), or CSRT's update() returned False, or
mcflow flagged them lost), mcflow's flagged frames and its frames more than 50 px off while not
flagged, and runtime. On scenes where a feature leaves the frame: how many frames after it is
wholly out mcflow flags it lost, and how many after it is half back in view it is re-acquired.

    python bench/track_accuracy.py [--clips a,b] [--quick] [--out bench/results/track_accuracy.json]
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import trackbench as tb  # noqa: E402

SYNTHETIC = {"synth_bounce": ("bounce", "pan"), "synth_pendulum": ("pendulum", "panzoom"),
             "synth_crossing": ("crossing", "panzoom"), "synth_twins": ("twins", "panzoom"),
             "synth_grow": ("grow", "pan"), "synth_exit": ("exit", "pan"), "synth_parts": ("parts", "pan")}
# Caveats of the real GT (from the data README) printed beside each clip's table.
CAVEATS = {
    "pingpong_bounce": "GT auto (HSV threshold); frames 0-5 amodal circle fits, 6-8 visible part only; "
                       "117-133 truncated by the left border (GT centre = visible part); no GT from 134.",
    "davis_soccerball": "GT human; boxes/centres are of the visible part (tree 3-7, pole 18-23), "
                        "so an amodal tracker is penalised there.",
    "pendulum_swing": "GT auto (circle fit), jitter 2-3 px; the circle can sit 3-6 px low and small.",
    "davis_swing": "GT human; the post hides the person at 4-11 and 49-56 (GT = visible part).",
    "davis_tennis": "GT human (player + racket, not the ball); articulated, the racket arc moves the "
                    "mask centroid.",
    "davis_motocross_jump": "GT human; fast pan/zoom, heavy blur; the bike fills half the frame at 15-22.",
}
SYNTH_NOTE = "GT exact (amodal centre; IoU vs the visible-part mask); H.264 crf 18, lighting 0.3, noise 2."


def feature_metrics(gt: tb.GroundTruth, mc: tb.McflowRun, name: str, csrt: tb.CsrtTrack) -> dict:
    """Both methods' metrics for one feature (see the module docstring)."""
    out = {}
    masks = [gt.mask(t) if gt.present[t] else None for t in range(gt.frames)]
    vis = gt.visible
    for method in ("mcflow", "csrt"):
        if method == "mcflow":
            if mc.error or name not in mc.centroids:
                out[method] = {"error": mc.error or f"feature {name!r} not in the tracker's output"}
                continue
            centers, failed = mc.centroids[name], None
            polys = mc.contours[name]
            boxes = np.array([[p[:, 0].min(), p[:, 1].min(), np.ptp(p[:, 0]), np.ptp(p[:, 1])] for p in polys])
            iou = [tb.mask_iou(tb.polygon_mask(polys[t], gt.height, gt.width), m) if m is not None and m.any()
                   else np.nan for t, m in enumerate(masks)]
            seconds = mc.seconds.get("total")
        else:
            centers, failed, boxes, seconds = csrt.centers, csrt.failed, csrt.boxes, csrt.seconds
            iou = None
        err = tb.center_errors(centers, gt.centers)
        flagged = mc.lost.get(name) if method == "mcflow" else None
        if flagged is not None:
            err_all, err = err, np.where(flagged, np.nan, err)
            failed = flagged
        lost = tb.lost_frames(err, gt.diag, failed)
        box_iou = tb.box_iou(boxes, gt.boxes)
        rec = {**tb.error_stats(err), "box_iou": tb.mean_or_none(box_iou),
               "iou": tb.mean_or_none(iou) if iou is not None else tb.mean_or_none(box_iou),
               "lost": int(lost.sum()), "gt_frames": int(gt.present.sum()), "seconds": seconds,
               "center_error": err, "lost_frames": np.flatnonzero(lost)}
        if flagged is not None:
            rec["flagged_lost"] = int(flagged.sum())
            rec["flagged_present"] = int((flagged & gt.present).sum())   # of the frames the object is in
            rec["off50"] = int(np.sum(np.nan_to_num(err, nan=0.0) > 50.0))
            rec["off50_unflagged_of_all"] = int(np.sum(np.nan_to_num(err_all, nan=0.0) > 50.0))
            rec["flagged_frames"] = np.flatnonzero(flagged)
            rec["scale"] = mc.scales[name]
        if vis is not None:
            rec["visible"] = tb.error_stats(np.where(vis >= 0.5, err, np.nan))
            rec["occluded"] = tb.error_stats(np.where(vis < 0.5, err, np.nan))
        if method == "mcflow":
            rec["occluded_flag_frames"] = int(mc.occluded[name].sum())
        out[method] = rec
    return out


def loss_latency(vis: np.ndarray, flagged: np.ndarray, outside: np.ndarray) -> dict:
    """Frames from the first frame a feature is wholly out of the frame (visibility 0, its centre
    outside the image) to the first frame it is flagged lost, and from the first frame it is at least
    half back in view to the first frame it is not flagged; {} when it never leaves."""
    gone = np.flatnonzero((vis == 0.0) & outside)
    if len(gone) == 0:
        return {}
    out_at = int(gone[0])
    flagged_after = np.flatnonzero(flagged[out_at:])
    back = np.flatnonzero((vis >= 0.5) & (np.arange(len(vis)) > gone[-1]))
    rec = {"lost_after": int(flagged_after[0]) if len(flagged_after) else None,
           "lost_before_out": int(np.argmax(flagged[:out_at][::-1] == 0)) if out_at and flagged[out_at - 1] else 0}
    if len(back):
        found = np.flatnonzero(~flagged[back[0]:])
        rec["reacquired_after"] = int(found[0]) if len(found) else None
    return rec


def evaluate(frames, gts: dict[str, tb.GroundTruth], outlines: dict[str, np.ndarray], frame: int,
             width: int, height: int, parents: dict | None = None, flow: bool = False) -> dict:
    boxes = {k: tb.polygon_box(p, width, height) for k, p in outlines.items()}
    csrt = tb.run_csrt(frames, boxes, frame, backward=True)
    mc = tb.run_mcflow(frames, outlines, frame, depth=True, parents=parents, flow=flow)
    feats = {k: feature_metrics(gts[k], mc, k, csrt[k]) for k in outlines}
    return {"outline_frame": frame, "outlines": outlines, "csrt_init_boxes": boxes, "features": feats,
            "mcflow": {"error": mc.error, "notes": mc.notes, "seconds": mc.seconds, "depth": mc.depth},
            "_homographies": mc.homographies}


def overlapping_pairs(scene) -> list[tuple[str, str]]:
    """(front, back) pairs of a scene's features where the front one hides at least a quarter of
    the back one in some frame (the back one's visibility at most 0.75 while only the front one
    is near it): the pairs whose depth order the footage shows. Features that never meet, or
    graze (a tenth of one hidden for a few frames), show none."""
    tr = scene.truth
    centre = {n: np.asarray(tr.center[n]) for n in tr.features}
    size = {n: 1.42 * tr.radius[n] * np.asarray(tr.scale[n]) for n in tr.features}

    def near(a, b):
        return np.linalg.norm(centre[a] - centre[b], axis=1) < size[a] + size[b]

    out = []
    for a in tr.features:
        for b in tr.features:
            if tr.depth[a] >= tr.depth[b]:
                continue
            alone = near(a, b) & (np.asarray(tr.visible[b]) <= 0.75)
            for c in tr.features:
                if c not in (a, b) and tr.depth[c] < tr.depth[b]:
                    alone &= ~near(c, b)
            if alone.any():
                out.append((a, b))
    return out


def run_synthetic(key: str, frames_n: int, flow: bool = False) -> dict:
    from mcflow.synth import make_scene

    kind, camera = SYNTHETIC[key]
    scene = make_scene(kind, width=640, height=360, frames=frames_n, fps=30.0, seed=0, camera=camera,
                       lighting=0.3, noise=2.0)
    with tempfile.TemporaryDirectory() as tmp:
        from mcflow.io import open_frames

        path = tb.encode_scene(scene, Path(tmp) / f"{key}.mp4")
        reader = open_frames(path)
        try:
            res = evaluate(tb.Frames(reader), {n: tb.scene_gt(scene, n) for n in scene.truth.features},
                           {k: np.asarray(v, np.float32) for k, v in scene.outlines.items()}, 0,
                           scene.width, scene.height, parents=scene.parents, flow=flow)
        finally:
            reader.close()
    res.update(kind=kind, camera=camera, size=[scene.width, scene.height], frames=frames_n, gt="exact",
               caveat=SYNTH_NOTE, truth_depth=dict(scene.truth.depth), truth_pairs=overlapping_pairs(scene))
    for name, feat in res["features"].items():
        mc = feat["mcflow"]
        if "flagged_frames" in mc:
            flagged = np.zeros(frames_n, bool)
            flagged[mc["flagged_frames"]] = True
            c = np.asarray(scene.truth.center[name])
            outside = (c[:, 0] < 0) | (c[:, 0] > scene.width - 1) | (c[:, 1] < 0) | (c[:, 1] > scene.height - 1)
            mc.update(loss_latency(np.asarray(scene.truth.visible[name]), flagged, outside))
            true_s = np.asarray(scene.truth.scale[name])
            seen = (np.asarray(scene.truth.visible[name]) >= 0.99) & ~flagged
            if np.ptp(true_s) < 1e-9 and seen.any():   # a feature of constant size
                ratio = np.asarray(mc["scale"])[seen] / true_s[seen] - 1.0
                mc["scale_drift"] = float(np.max(np.abs(ratio)))
                mc["scale_drift_end"] = float(abs(np.median(ratio[-10:])))   # the trend, not the jitter
    h = res.pop("_homographies")
    if h is not None:
        res["camera_gap_px_median"] = float(np.median(tb.homography_gap(h, scene.truth.camera, 640, 360)))
    return res


def run_real(clip: str, flow: bool = False) -> dict:
    d = tb.DATA / clip
    gt = tb.load_clip_gt(d)
    f = tb.outline_frame(gt)
    outline = tb.outline_from_mask(gt.mask(f))
    frames = tb.open_clip_frames(d)
    res = evaluate(frames, {clip: gt}, {clip: outline}, f, gt.width, gt.height, flow=flow)
    res.update(size=[gt.width, gt.height], frames=gt.frames, gt=gt.quality, caveat=CAVEATS.get(clip, ""))
    from mcflow.vision.tracks import polygon_centroid

    x, y, w, h = res["csrt_init_boxes"][clip]
    res["start_offsets_px"] = {
        "outline_centroid": float(np.hypot(*(polygon_centroid(outline) - gt.centers[f]))),
        "outline_box_centre": float(np.hypot(x + w / 2 - gt.centers[f][0], y + h / 2 - gt.centers[f][1]))}
    h = res.pop("_homographies")
    if h is not None and (d / "homographies.txt").exists():
        ref = tb.load_homographies_txt(d / "homographies.txt")
        res["camera_gap_px_median"] = float(np.median(tb.homography_gap(h, ref, gt.width, gt.height)))
    return res


def print_clip(name: str, res: dict) -> None:
    w, h = res["size"]
    print(f"\n== {name}  ({w}x{h}, {res['frames']} frames, outline at frame {res['outline_frame']}, GT {res['gt']})")
    rows, errors, latency = [], [], []
    for feat, methods in res["features"].items():
        for method, m in methods.items():
            label = "mcflow" if method == "mcflow" else "CSRT"
            if "error" in m:
                rows.append([feat, label] + ["n/a"] * 9)
                errors.append(f"{label} on {feat}: {m['error']}")
                continue
            occ = tb.fmt(m["occluded"]["median"]) if "occluded" in m else "-"
            rows.append([feat, label, tb.fmt(m["median"]), tb.fmt(m["p95"]), occ, tb.fmt(m["iou"], ".3f"),
                         tb.fmt(m["box_iou"], ".3f"), f"{m['lost']}/{m['gt_frames']}", m.get("flagged_lost", "-"),
                         m.get("off50", "-"), tb.fmt(m["seconds"], ".2f")])
            if "lost_after" in m:
                back = m.get("reacquired_after", "never back in view")
                latency.append(f"{feat} left the frame: flagged lost {m['lost_after']} frame(s) after it was wholly "
                               f"out ({m['lost_before_out']} before), re-acquired {back} frame(s) after it was half back")
    print(tb.format_table(["feature", "method", "med px", "p95 px", "med occ", "IoU", "boxIoU", "lost", "flagged",
                           ">50px", "time s"], rows))
    mc = res["mcflow"]
    extra = []
    if mc["seconds"]:
        extra.append("mcflow stages: " + ", ".join(f"{k} {v:.2f}s" for k, v in mc["seconds"].items() if k != "total"))
    if mc["depth"] is not None:
        d = ", ".join(f"{k}={v}" for k, v in mc["depth"].items())
        if "truth_depth" in res:
            ok = depth_ok(mc["depth"], res["truth_pairs"])
            d += (f" (truth {', '.join(f'{k}={v}' for k, v in res['truth_depth'].items())}; the pairs that overlap: "
                  f"{'ok' if ok else 'WRONG'})")
        extra.append(f"depth {d}")
    if "camera_gap_px_median" in res:
        ref = "truth" if res["gt"] == "exact" else "Omnimatte est. homographies"
        extra.append(f"camera vs {ref}: median {res['camera_gap_px_median']:.2f} px")
    for line in sorted(set(errors)) + latency + extra + [n.strip().splitlines()[-1] for n in mc["notes"]]:
        print("  " + line)
    print("  flagged: frames mcflow flags lost (excluded from its errors, counted in 'lost'); >50px: frames more than"
          " 50 px off while not flagged.")
    print("  IoU: mcflow = filled contour vs GT mask, CSRT = box vs GT box; boxIoU = both as boxes."
          + (" med occ: median error where visibility < 0.5." if res["gt"] == "exact" else ""))
    print("  time: mcflow = camera + track + depth for all features, frame decoding included;"
          " CSRT = its init()/update() calls for this feature")
    if "start_offsets_px" in res:
        o = res["start_offsets_px"]
        print(f"  at the outline frame the polygon's centroid is {o['outline_centroid']:.1f} px and its box centre "
              f"{o['outline_box_centre']:.1f} px from the GT centre (the rough outline's own bias, in both trackers)")
    print(f"  caveat: {res['caveat']}")


def verdicts(name: str, res: dict) -> list[str]:
    lines = []
    for feat, m in res["features"].items():
        a, b = m["mcflow"], m["csrt"]
        label = name if len(res["features"]) == 1 else f"{name}:{feat}"
        if "error" in a:
            lines.append(f"{label}: mcflow {a['error']}; CSRT median {tb.fmt(b['median'])} px, IoU {tb.fmt(b['iou'], '.3f')}")
            continue
        med = a["median"] is not None and b["median"] is not None and a["median"] < b["median"]
        iou = a["iou"] is not None and b["iou"] is not None and a["iou"] > b["iou"]
        verdict = ("beats CSRT on both" if med and iou else "beats CSRT on median error only" if med
                   else "beats CSRT on IoU only" if iou else "does NOT beat CSRT")
        lines.append(f"{label}: mcflow {verdict}: median {tb.fmt(a['median'])} vs {tb.fmt(b['median'])} px, "
                     f"IoU {tb.fmt(a['iou'], '.3f')} vs {tb.fmt(b['iou'], '.3f')}, lost {a['lost']} vs {b['lost']}")
    return lines


def depth_ok(codes: dict, pairs) -> bool:
    """Whether depth ``codes`` put the front feature of every overlapping (front, back) pair nearer."""
    return all(codes.get(a, 0) < codes.get(b, 0) for a, b in pairs)


def figures(results: dict) -> list[list[str]]:
    """Issue 13's figures, one row each: [clip, figure, value, target, ok]."""
    rows = []

    def row(clip, what, value, target, ok):
        rows.append([clip, what, value, target, "ok" if ok else "MISSED"])

    for clip, res in results.items():
        for feat, m in res["features"].items():
            a, b = m["mcflow"], m["csrt"]
            if "error" in a:
                row(clip, f"{feat}: runs", a["error"], "runs", False)
                continue
            label = feat if len(res["features"]) > 1 else ""
            if res["gt"] == "exact":
                vis = a.get("visible", {})
                row(clip, f"{label} median px (visible)".strip(), tb.fmt(vis.get("median")), "<= 1",
                    (vis.get("median") or 0) <= 1.0)
                row(clip, f"{label} p95 px (visible)".strip(), tb.fmt(vis.get("p95")), "<= 3", (vis.get("p95") or 0) <= 3.0)
                if "scale_drift" in a:
                    row(clip, f"{label} constant size: largest |s - 1| (visible)".strip(),
                        f"{100 * a['scale_drift']:.1f}% (end {100 * a['scale_drift_end']:.1f}%)", "<= 1%",
                        a["scale_drift"] <= 0.01)
                occ = a.get("occluded", {}).get("median")
                if occ is not None:
                    row(clip, f"{label} median px (occluded)".strip(), tb.fmt(occ), "<= 3", occ <= 3.0)
                if "lost_after" in a:
                    row(clip, f"{label} flagged lost after leaving".strip(), str(a["lost_after"]), "<= 3 frames",
                        a["lost_after"] is not None and a["lost_after"] <= 3)
                    back = a.get("reacquired_after")
                    row(clip, f"{label} re-acquired after returning".strip(), str(back), "<= 3 frames",
                        back is not None and back <= 3)
            else:
                if clip in tb.RIGID_CLIPS:
                    row(clip, ">50 px off, not flagged lost", str(a["off50"]), "0", a["off50"] == 0)
                share = a["flagged_present"] / max(a["gt_frames"], 1)
                row(clip, "frames flagged lost (of those it is in)", f"{a['flagged_present']}/{a['gt_frames']}",
                    "<= 10%", share <= 0.10)
                row(clip, "p95 px vs CSRT", f"{tb.fmt(a['p95'])} vs {tb.fmt(b['p95'])}", "<= CSRT",
                    a["p95"] is not None and b["p95"] is not None and a["p95"] <= b["p95"])
                row(clip, "IoU vs CSRT box IoU", f"{tb.fmt(a['iou'], '.3f')} vs {tb.fmt(b['iou'], '.3f')}", ">= CSRT",
                    a["iou"] is not None and b["iou"] is not None and a["iou"] >= b["iou"])
        if res["gt"] == "exact" and res["mcflow"]["depth"] is not None and len(res["features"]) > 1:
            ok = depth_ok(res["mcflow"]["depth"], res["truth_pairs"])
            row(clip, f"depth order ({len(res['truth_pairs'])} overlapping pairs)", "exact" if ok else "wrong",
                "exact", ok)
        if len(res["features"]) >= 4 and res["mcflow"]["seconds"]:
            secs = res["mcflow"]["seconds"]["total"]
            csrt = sum(m["csrt"]["seconds"] or 0 for m in res["features"].values())
            row(clip, f"camera+track+depth s ({len(res['features'])} features; CSRT {csrt:.1f} s)", f"{secs:.1f}",
                "<= 8", secs <= 8.0)
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clips", default="", help="comma-separated clip names (synth_bounce, synth_pendulum, "
                        "synth_crossing, or a folder of ../shared/data); default: all")
    parser.add_argument("--quick", action="store_true", help="90-frame synthetic scenes instead of 120")
    parser.add_argument("--flow", action="store_true", help="track with the dense-flow measurement on "
                        "(the track node's flow=true); default output track_accuracy_flow.json")
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    out = args.out or tb.RESULTS / ("track_accuracy_flow.json" if args.flow else "track_accuracy.json")
    real = [c for c in tb.REAL_CLIPS if (tb.DATA / c / "centers.csv").exists()]
    names = [c.strip() for c in args.clips.split(",") if c.strip()] or [*SYNTHETIC, *real]
    unknown = [c for c in names if c not in SYNTHETIC and not (tb.DATA / c / "centers.csv").exists()]
    if unknown:
        parser.error(f"unknown clip(s) {unknown}; known: {[*SYNTHETIC, *real]}")
    missing = tb.mcflow_missing()
    if missing:
        print(f"mcflow: not available ({missing}); only CSRT runs")
    results, summary, t_all = {}, [], time.perf_counter()
    for name in names:
        t0 = time.perf_counter()
        res = (run_synthetic(name, 90 if args.quick else 120, args.flow) if name in SYNTHETIC
               else run_real(name, args.flow))
        res["wall_s"] = time.perf_counter() - t0
        results[name] = res
        print_clip(name, res)
        summary += verdicts(name, res)
    wall = time.perf_counter() - t_all
    print("\n== summary (mcflow vs CSRT: median centre error, IoU as in the tables)")
    for line in summary:
        print("  " + line)
    checks = figures(results)
    print("\n== issue 13's figures")
    print(tb.format_table(["clip", "figure", "value", "target", ""], checks))
    missed = sum(r[-1] != "ok" for r in checks)
    print(f"  {len(checks) - missed} of {len(checks)} met")
    print(f"total wall time {wall:.1f} s (1-min load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs)")
    tb.write_json(out, {"benchmark": "track_accuracy", "quick": args.quick, "flow": args.flow, "clips": results,
                             "summary": summary, "figures": checks, "wall_s": wall, "mcflow_missing": missing,
                             "machine": {"python": platform.python_version(), "opencv": cv2.__version__,
                                         "cpu": platform.processor() or platform.machine()}})
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
