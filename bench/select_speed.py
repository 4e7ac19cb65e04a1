"""Benchmark: the H-filter (Eq. 3) choosing streak sections, against clip length.

Synthetic section sets: 4 balls (radius 15-25 px) bounce around a 1280x720 box under gravity;
each has 12 correspondence trails on its trailing edge (points on the back half of its outline,
spread over +-75 degrees about the reverse of the motion), cut into smooth sections every 15-25
frames and at every bounce. Every clip length T is cut from one 600-frame (the longest) clip, so
the number of sections, and the work per frame, grow linearly with T.
``select_sections`` runs with the ``select`` weights of ``styles/default.yaml``; best of a few
runs for T = 150, 300, 600. Target: <= 2 s at T = 300, time about linear in T. The table also
gives the candidate pairs (co-existing sections whose boxes come within w): the filter measures
overlaps only for those, so time per pair should stay flat while the crossings of the balls
make the pair count wander a little from proportional.

    python bench/select_speed.py [--frames 150 300 600] [--repeat 3] [--out bench/results/select_speed.json]
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mcflow.cues.hfilter import select_sections
from mcflow.cues.model import SectionSet, SmoothSection

REPO = Path(__file__).resolve().parents[1]
WIDTH, HEIGHT = 1280, 720
FEATURES = 4
TRAILS = 12
K = 64
SEED = 20240612
TARGET_S = 2.0


def bounce_path(rng: np.random.Generator, frames: int, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Centroid per frame of a ball under gravity bouncing elastically off the walls (so the
    workload per frame does not drift with T), and the bounce flags (``True`` at frame t when the
    motion reflected between t and t + 1)."""
    pos = np.array([rng.uniform(radius, WIDTH - radius), rng.uniform(radius, HEIGHT / 2)])
    vel = np.array([rng.choice([-1.0, 1.0]) * rng.uniform(5.0, 10.0), rng.uniform(-4.0, 4.0)])
    path, bounce = np.zeros((frames + 1, 2)), np.zeros(frames + 1, bool)
    for t in range(frames + 1):
        path[t] = pos
        vel = vel + (0.0, 0.4)
        pos = pos + vel
        for axis, size in ((0, WIDTH), (1, HEIGHT)):
            if pos[axis] < radius or pos[axis] > size - radius:
                edge = radius if pos[axis] < radius else size - radius
                pos[axis] = 2 * edge - pos[axis]
                vel[axis] = -vel[axis]
                bounce[t] = True
    return path, bounce


def make_section(feature: str, trail: int, t0: int, pts: np.ndarray, curvature: np.ndarray, hull_dist: np.ndarray):
    """A smooth section through the data points ``pts`` (frames t0..t0+n-1), its curve ``G`` the
    data polyline resampled evenly by arc length."""
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    if arc[-1] < 1e-6:
        return None
    at = np.linspace(0.0, arc[-1], K)
    curve = np.stack([np.interp(at, arc, pts[:, 0]), np.interp(at, arc, pts[:, 1])], 1)
    return SmoothSection(
        feature=feature, trail=trail, kind="parabola", params=np.zeros(6), t0=t0, t1=t0 + len(pts) - 1,
        points=pts, curve=curve, s=arc / arc[-1], curvature=curvature, hull_dist=hull_dist, residual=0.0,
    )  # fmt: skip


def make_sections(frames: int, horizon: int | None = None, seed: int = SEED) -> SectionSet:
    """The sections of the first ``frames`` frames of a ``horizon``-frame clip (default: the same
    length): clips of different lengths cut from one horizon share their sections, so timings
    compare like with like."""
    horizon = max(frames, horizon or frames)
    rng = np.random.default_rng(seed)
    out, trail_index = [], 0
    for f in range(FEATURES):
        radius = rng.uniform(15.0, 25.0)
        path, bounce = bounce_path(rng, horizon, radius)
        back = -np.diff(path, axis=0)  # reverse of the motion from t to t + 1
        heading = np.arctan2(back[:, 1], back[:, 0])
        for k, phi in enumerate(np.radians(np.linspace(-75.0, 75.0, TRAILS))):
            a = heading + phi
            pts = path[:-1] + radius * np.stack([np.cos(a), np.sin(a)], 1)
            curv = np.abs(1.0 / radius + rng.normal(0.0, 0.004, horizon))
            hull = np.full(horizon, rng.uniform(0.0, 3.0))
            t = 0
            while t < horizon - 2:
                end = min(t + int(rng.integers(15, 26)), horizon - 1)
                hit = np.flatnonzero(bounce[t:end])
                if len(hit):
                    end = t + int(hit[0])
                if end - t >= 2 and end < frames:
                    sec = make_section(f"ball{f}", trail_index, t, pts[t : end + 1], curv[t : end + 1], hull[t : end + 1])
                    if sec is not None:
                        out.append(sec)
                # sections of a trail meet at a frame, except across a bounce (the trail jumps)
                t = end + 1 if len(hit) else end
            trail_index += 1
    return SectionSet(frames=frames, sections=tuple(out))


def candidate_pairs(sections: SectionSet, w: float) -> int:
    """Pairs of sections that co-exist in time and whose curves' boxes come within ``w``: the
    pairs whose overlap the filter may have to measure (the workload, besides the section count)."""
    secs = sorted(sections.sections, key=lambda x: x.t0)
    t0 = np.array([x.t0 for x in secs])
    t1 = np.array([x.t1 for x in secs])
    lo = np.array([x.curve.min(axis=0) for x in secs])
    hi = np.array([x.curve.max(axis=0) for x in secs])
    count = 0
    for i in range(len(secs)):
        j = slice(i + 1, int(np.searchsorted(t0, t1[i], side="right")))
        near = np.all((lo[j] - hi[i] <= w) & (lo[i] - hi[j] <= w), axis=1)
        count += int(np.count_nonzero(near & (t1[j] >= t0[i])))
    return count


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, nargs="+", default=[150, 300, 600])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "results" / "select_speed.json")
    args = parser.parse_args(argv)

    weights = yaml.safe_load((REPO / "styles" / "default.yaml").read_text())["select"]
    rows = []
    for frames in args.frames:
        sections = make_sections(frames, horizon=max(args.frames))
        times, selection = [], None
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            selection = select_sections(sections, **weights)
            times.append(time.perf_counter() - t0)
        n = len(sections.sections)
        pairs = candidate_pairs(sections, weights["w"])
        rows.append({
            "frames": frames, "sections": n, "candidate_pairs": pairs, "chosen": len(selection.index),
            "best_s": min(times), "runs_s": times, "s_per_section": min(times) / max(n, 1),
            "us_per_pair": min(times) / max(pairs, 1) * 1e6, "H": float(sum(selection.gains)),
        })  # fmt: skip

    by_frames = {r["frames"]: r for r in rows}
    ratio = pair_ratio = None
    if 300 in by_frames and 600 in by_frames:
        ratio = by_frames[600]["best_s"] / by_frames[300]["best_s"]
        pair_ratio = by_frames[600]["candidate_pairs"] / by_frames[300]["candidate_pairs"]
    result = {
        "benchmark": "select_speed",
        "features": FEATURES,
        "trails_per_feature": TRAILS,
        "seed": SEED,
        "weights": weights,
        "target_s_at_300": TARGET_S,
        "runs": rows,
        "ratio_600_over_300": ratio,
        "pair_ratio_600_over_300": pair_ratio,
        "machine": {"python": platform.python_version(), "numpy": np.__version__, "cpu": platform.processor() or platform.machine()},
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")

    print(f"H-filter, {FEATURES} features x {TRAILS} trails, default select weights, best of {args.repeat}")
    print(f"{'frames':>7}{'sections':>10}{'pairs':>8}{'chosen':>8}{'seconds':>10}{'ms/section':>12}{'us/pair':>9}")
    for r in rows:
        print(
            f"{r['frames']:>7}{r['sections']:>10}{r['candidate_pairs']:>8}{r['chosen']:>8}{r['best_s']:>10.3f}"
            f"{r['s_per_section'] * 1e3:>12.3f}{r['us_per_pair']:>9.1f}"
        )
    if ratio is not None:
        print(f"time ratio 600/300 frames: {ratio:.2f} (linear = 2.0; candidate pairs grew {pair_ratio:.2f}x)")
    if 300 in by_frames:
        best = by_frames[300]["best_s"]
        verdict = "meets" if best <= TARGET_S else "MISSES"
        print(f"T=300: {best:.3f} s, {verdict} the {TARGET_S:.0f} s target; wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
