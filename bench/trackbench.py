"""Shared helpers of the tracking benchmarks (``track_accuracy.py``, ``track_speed.py``).

Ground truth of the real clips (``../shared/data``) and of the synthetic scenes, a user-like
outline from a GT mask, the metrics (centre error, polygon/box IoU, frames lost), the OpenCV CSRT
baseline, the mcflow pipeline (camera -> track -> depth) behind one call, and table/JSON output.

Conventions: images are (H, W, 3) uint8 RGB; points are (x, y) pixels of the frame they belong
to; boxes are ``(x, y, w, h)`` with (x, y) the top-left pixel; a missing value is NaN.
"""

from __future__ import annotations

import csv
import json
import math
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[1]
DATA = REPO.parent / "shared" / "data"
RESULTS = Path(__file__).resolve().parent / "results"
REAL_CLIPS = ("pingpong_bounce", "davis_soccerball", "pendulum_swing", "davis_swing", "davis_tennis",
              "davis_motocross_jump", "davis_bmx_bumps", "davis_bus", "davis_dance_jump", "davis_drift_chicane",
              "davis_drift_turn", "davis_horsejump_low", "davis_motocross_bumps", "davis_scooter_black")
# The rigid movers of issue 13's figures (no frame more than 50 px off unless flagged lost).
RIGID_CLIPS = ("davis_bus", "davis_drift_chicane", "davis_drift_turn", "davis_scooter_black", "davis_soccerball",
               "pingpong_bounce", "pendulum_swing")

# ---------------------------------------------------------------------------------- frames
class Frames:
    """A frame source (``len`` and ``get(t)`` -> RGB) over anything indexable by frame."""

    def __init__(self, reader):
        self.reader = reader
        self.get = reader.__getitem__

    def __len__(self) -> int:
        return len(self.reader)


def open_clip_frames(clip_dir: Path) -> Frames:
    from mcflow.io import open_frames

    # The clip's meta.json gives the rate; DAVIS states none ("fps": null) and is usually taken as
    # 24 fps (../shared/data/README.md). Tracking works in frames, so the rate only labels the clip.
    meta = json.loads((Path(clip_dir) / "meta.json").read_text())
    return Frames(open_frames(Path(clip_dir) / "frames", fps=meta.get("fps") or 24))


def encode_scene(scene, path: Path, crf: int = 18) -> Path:
    """Render a synthetic scene frame by frame into an H.264 file (streamed)."""
    from mcflow.io import VideoWriter

    with VideoWriter(path, scene.width, scene.height, Fraction(scene.fps).limit_denominator(1001), crf=crf) as w:
        for t in range(len(scene)):
            w.write(scene.frame(t))
    return Path(path)


# ---------------------------------------------------------------------------------- ground truth
@dataclass
class GroundTruth:
    """Per-frame GT of one object over a clip of ``frames`` frames (NaN where absent).

    ``centers`` (T, 2) image px; ``boxes`` (T, 4) ``x, y, w, h``; ``diag`` (T,) px, the object
    size used by the frames-lost threshold; ``mask(t)`` -> (H, W) bool or None; ``visible`` (T,)
    fraction in [0, 1] where known (synthetic), else None.
    """

    name: str
    frames: int
    width: int
    height: int
    centers: np.ndarray
    boxes: np.ndarray
    diag: np.ndarray
    mask: Callable[[int], np.ndarray | None]
    quality: str
    status: list[str] | None = None
    visible: np.ndarray | None = None

    @property
    def present(self) -> np.ndarray:
        """(T,) bool: frames with a GT centre."""
        return np.isfinite(self.centers[:, 0])


def read_csv_rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def per_frame(rows: list[dict[str, str]], frames: int, columns: tuple[str, ...]) -> np.ndarray:
    """(T, len(columns)) float64 from CSV rows keyed by ``frame`` (object 1); NaN where no row."""
    out = np.full((frames, len(columns)), np.nan)
    for r in rows:
        if int(r.get("object_id", 1)) != 1:
            continue
        out[int(r["frame"])] = [float(r[c]) for c in columns]
    return out


def load_clip_gt(clip_dir: Path) -> GroundTruth:
    """GT of a real clip folder: centers.csv, boxes.csv, masks/*.png (0/1), status.csv if any."""
    clip_dir = Path(clip_dir)
    meta = json.loads((clip_dir / "meta.json").read_text())
    n, w, h = int(meta["frames"]), int(meta["width"]), int(meta["height"])
    centers = per_frame(read_csv_rows(clip_dir / "centers.csv"), n, ("cx", "cy"))
    boxes = per_frame(read_csv_rows(clip_dir / "boxes.csv"), n, ("x", "y", "w", "h"))
    status = None
    if (clip_dir / "status.csv").exists():
        status = [""] * n
        for r in read_csv_rows(clip_dir / "status.csv"):
            status[int(r["frame"])] = r["status"]

    def mask(t: int) -> np.ndarray | None:
        p = clip_dir / "masks" / f"{t:05d}.png"
        m = cv2.imread(str(p), cv2.IMREAD_UNCHANGED) if p.exists() else None
        return None if m is None else m > 0

    note = str(meta.get("gt", "")).lower()
    quality = "auto" if "auto" in note else "human" if "human" in note else "unknown"
    return GroundTruth(clip_dir.name, n, w, h, centers, boxes, np.hypot(boxes[:, 2], boxes[:, 3]), mask,
                       quality, status)


def load_homographies_txt(path: Path) -> np.ndarray:
    """(T, 3, 3) frame t -> frame 0 from an Omnimatte ``homographies.txt`` (rows are x_t = H_t x_0)."""
    rows = [line.split() for line in Path(path).read_text().splitlines()[2:] if line.strip()]
    h = np.array(rows, np.float64).reshape(-1, 3, 3)
    return np.linalg.inv(h)


def outline_frame(gt: GroundTruth) -> int:
    """The first frame where the object is fully visible: status 'visible' if given, else 0."""
    if gt.status is not None:
        return next(t for t, s in enumerate(gt.status) if s == "visible")
    return 0


CLIP_ANALYSIS = """mcflow: 1
nodes:
  source:     {{op: read_video, params: {{path: {frames}, fps: {fps}}}}}
  camera:     {{op: camera, inputs: {{frames: source}}}}
  track:      {{op: track, inputs: {{frames: source, camera: camera}},
               params: {{outlines: {mask}, names: [obj], frame: {frame}}}}}
  depth:      {{op: depth, inputs: {{track: track}}}}
  trails:     {{op: trails, inputs: {{track: track}}}}
  sections:   {{op: sections, inputs: {{trails: trails}}}}
  select:     {{op: select, inputs: {{sections: sections}}}}
"""


def clip_graph_text(clip: Path, nodes: str) -> tuple[str, int]:
    """(graph YAML, outline frame): a real clip of ../shared/data tracked from its GT mask at the first
    fully visible frame (:func:`outline_frame`), its analysis up to the H-filter (``source``,
    ``camera``, ``track``, ``depth``, ``trails``, ``sections``, ``select``), then ``nodes``: more
    node lines, indented as under ``nodes:``."""
    gt = load_clip_gt(clip)
    fps = json.loads((clip / "meta.json").read_text()).get("fps") or 24
    f0 = outline_frame(gt)
    head = CLIP_ANALYSIS.format(frames=json.dumps(str(clip / "frames")), fps=fps,
                                mask=json.dumps(str(clip / "masks" / f"{f0:05d}.png")), frame=f0)
    return head + nodes, f0


def scene_gt(scene, name: str) -> GroundTruth:
    """GT of one feature of a synthetic scene: amodal centres, visible-part masks and boxes."""
    tr = scene.truth
    k = tr.features.index(name) + 1
    vis = np.asarray(tr.visible[name], np.float64)
    centers = np.array(tr.center[name], np.float64)
    centers[vis <= 0] = np.nan
    # Amodal bounding-box diagonal in image px: 2 r sqrt(2) times the feature's and the camera's scale.
    zoom = np.sqrt(np.abs(np.linalg.det(np.asarray(tr.camera)[:, :2, :2])))
    diag = 2.0 * math.sqrt(2.0) * tr.radius[name] * np.asarray(tr.scale[name]) / zoom
    boxes = np.full((len(scene), 4), np.nan)
    for t in range(len(scene)):
        m = scene.mask(t) == k
        if m.any():
            boxes[t] = cv2.boundingRect(m.astype(np.uint8))

    def mask(t: int) -> np.ndarray:
        return scene.mask(t) == k

    return GroundTruth(f"{scene.kind}:{name}", len(scene), scene.width, scene.height, centers, boxes, diag, mask,
                       "exact", None, vis)


# ---------------------------------------------------------------------------------- outlines
def segments_cross(poly: np.ndarray) -> bool:
    """True if two non-adjacent edges of the closed polygon (N, 2) intersect."""
    p = np.asarray(poly, np.float64)
    n = len(p)
    a, b = p, np.roll(p, -1, axis=0)

    def orient(p0, p1, q):
        return np.sign((p1[..., 0] - p0[..., 0]) * (q[..., 1] - p0[..., 1])
                       - (p1[..., 1] - p0[..., 1]) * (q[..., 0] - p0[..., 0]))

    for i in range(n):
        j = np.arange(i + 2, n)
        if i == 0:
            j = j[j != n - 1]
        if not len(j):
            continue
        d1, d2 = orient(a[i], b[i], a[j]), orient(a[i], b[i], b[j])
        d3, d4 = orient(a[j], b[j], a[i]), orient(a[j], b[j], b[i])
        if np.any((d1 * d2 < 0) & (d3 * d4 < 0)):
            return True
    return False


def outline_from_mask(mask: np.ndarray, dilate: int = 5, points: tuple[int, int] = (20, 40)) -> np.ndarray:
    """A rough user polygon around a GT mask: its largest component dilated by ``dilate`` px,
    the outer contour simplified (Douglas-Peucker) to ``points[0]..points[1]`` vertices, simple.

    Returns (N, 2) float32 image px.
    """
    m = (np.asarray(mask) > 0).astype(np.uint8)
    n, lab, stats, _ = cv2.connectedComponentsWithStats(m, connectivity=8)
    if n < 2:
        raise ValueError("empty mask: nothing to outline")
    comp = (lab == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))).astype(np.uint8)
    comp = cv2.dilate(comp, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * dilate + 1, 2 * dilate + 1)))
    contours, _ = cv2.findContours(comp, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    c = max(contours, key=cv2.contourArea)
    lo, hi = 0.0, cv2.arcLength(c, True) / 8.0
    best = c
    target = (points[0] + points[1]) // 2
    for _ in range(30):
        eps = 0.5 * (lo + hi)
        poly = cv2.approxPolyDP(c, eps, True)
        if points[0] <= len(poly) <= points[1] and not segments_cross(poly[:, 0]):
            best = poly
            if len(poly) == target:
                break
        if len(poly) > target:
            lo = eps
        else:
            hi = eps
    if len(best) > points[1]:  # tiny or odd shape: subsample the dense contour evenly
        best = best[np.linspace(0, len(best), points[1], endpoint=False).astype(int)]
    return best[:, 0].astype(np.float32)


def polygon_box(poly: np.ndarray, width: int, height: int) -> tuple[int, int, int, int]:
    """Integer ``(x, y, w, h)`` bounding box of a polygon, clipped to the image."""
    p = np.asarray(poly, np.float64)
    x0, y0 = max(0, int(np.floor(p[:, 0].min()))), max(0, int(np.floor(p[:, 1].min())))
    x1, y1 = min(width, int(np.ceil(p[:, 0].max())) + 1), min(height, int(np.ceil(p[:, 1].max())) + 1)
    return x0, y0, max(1, x1 - x0), max(1, y1 - y0)


# ---------------------------------------------------------------------------------- metrics
def center_errors(pred: np.ndarray, gt: np.ndarray) -> np.ndarray:
    """(T,) Euclidean distance in px between (T, 2) predicted and GT centres; NaN where either is."""
    return np.hypot(*(np.asarray(pred, np.float64) - np.asarray(gt, np.float64)).T)


def error_stats(err: np.ndarray) -> dict:
    """Median, 95th percentile and count of the finite errors (None when there are none)."""
    e = np.asarray(err, np.float64)
    e = e[np.isfinite(e)]
    if not len(e):
        return {"median": None, "p95": None, "n": 0}
    return {"median": float(np.median(e)), "p95": float(np.percentile(e, 95)), "n": len(e)}


def lost_frames(err: np.ndarray, diag: np.ndarray, failed: np.ndarray | None = None,
                floor: float = 20.0) -> np.ndarray:
    """(T,) bool: a GT frame whose centre error exceeds ``max(floor, diag / 2)``, or where the
    tracker itself reported failure (``failed``). Frames without GT are never lost."""
    err, diag = np.asarray(err, np.float64), np.asarray(diag, np.float64)
    has = np.isfinite(err)
    thr = np.maximum(floor, np.where(np.isfinite(diag), diag / 2.0, 0.0))
    lost = has & (np.where(has, err, 0.0) > thr)
    if failed is not None:
        lost |= has & np.asarray(failed, bool)
    return lost


def box_iou(a, b) -> np.ndarray:
    """IoU of ``(..., 4)`` boxes ``x, y, w, h`` (broadcast); NaN where either is NaN."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    ix = np.clip(np.minimum(a[..., 0] + a[..., 2], b[..., 0] + b[..., 2]) - np.maximum(a[..., 0], b[..., 0]), 0, None)
    iy = np.clip(np.minimum(a[..., 1] + a[..., 3], b[..., 1] + b[..., 3]) - np.maximum(a[..., 1], b[..., 1]), 0, None)
    inter = ix * iy
    union = a[..., 2] * a[..., 3] + b[..., 2] * b[..., 3] - inter
    with np.errstate(invalid="ignore"):
        iou = np.where(union > 0, inter / np.where(union > 0, union, 1.0), 0.0)
    return np.where(np.isfinite(a).all(-1) & np.isfinite(b).all(-1), iou, np.nan)


def polygon_mask(poly: np.ndarray, height: int, width: int) -> np.ndarray:
    """(H, W) bool: pixels whose centre lies inside the polygon (even-odd rule, exact for
    sub-pixel vertices; cv2.fillPoly would also take every pixel the outline touches)."""
    out = np.zeros((height, width), bool)
    p = np.asarray(poly, np.float64)
    if len(p) < 3 or not np.all(np.isfinite(p)):
        return out
    x0, y0 = max(0, int(np.ceil(p[:, 0].min()))), max(0, int(np.ceil(p[:, 1].min())))
    x1, y1 = min(width - 1, int(np.floor(p[:, 0].max()))), min(height - 1, int(np.floor(p[:, 1].max())))
    if x0 > x1 or y0 > y1:
        return out
    xs, ys = np.arange(x0, x1 + 1, dtype=np.float64), np.arange(y0, y1 + 1, dtype=np.float64)
    inside = np.zeros((len(ys), len(xs)), bool)
    for (ax, ay), (bx, by) in zip(p, np.roll(p, -1, axis=0)):
        rows = (ay > ys) != (by > ys)  # the edge spans this row's centre line (half-open)
        if not rows.any():
            continue
        xint = ax + (ys[rows] - ay) * (bx - ax) / (by - ay)
        inside[rows] ^= xs[None, :] < xint[:, None]
    out[y0:y1 + 1, x0:x1 + 1] = inside
    return out


def mask_iou(a: np.ndarray, b: np.ndarray) -> float:
    """IoU of two boolean masks (0 when both are empty)."""
    union = np.count_nonzero(a | b)
    return float(np.count_nonzero(a & b) / union) if union else 0.0


def mean_or_none(values) -> float | None:
    v = np.asarray(values, np.float64)
    v = v[np.isfinite(v)]
    return float(v.mean()) if len(v) else None


def homography_gap(ha: np.ndarray, hb: np.ndarray, width: int, height: int, n: int = 10) -> np.ndarray:
    """(T,) median distance in px between where two (T, 3, 3) homography sequences send an
    ``n`` x ``n`` grid over the frame."""
    gx, gy = np.meshgrid(np.linspace(0, width - 1, n), np.linspace(0, height - 1, n))
    pts = np.stack([gx.ravel(), gy.ravel(), np.ones(n * n)])

    def send(h):
        q = np.asarray(h, np.float64) @ pts
        return q[:, :2] / q[:, 2:3]

    return np.median(np.linalg.norm(send(ha) - send(hb), axis=1), axis=1)


# ---------------------------------------------------------------------------------- CSRT
@dataclass
class CsrtTrack:
    """CSRT output per frame: ``boxes`` (T, 4) (the last good box is held where update() failed;
    NaN outside the tracked range), ``failed`` (T,) update() returned False, ``seconds`` spent in
    init()/update() only."""

    boxes: np.ndarray
    failed: np.ndarray
    seconds: float = 0.0

    @property
    def centers(self) -> np.ndarray:
        return self.boxes[:, :2] + self.boxes[:, 2:] / 2.0


def run_csrt(frames, boxes: dict[str, tuple[int, int, int, int]], frame: int = 0,
             backward: bool = True) -> dict[str, CsrtTrack]:
    """One CSRT tracker per feature, initialised at ``frame`` on its box, run forward to the end
    (and backward to frame 0 when ``backward`` and ``frame > 0``). Frames are read once per pass
    and shared by the trackers (BGR, as OpenCV expects)."""
    n = len(frames)
    out = {k: CsrtTrack(np.full((n, 4), np.nan), np.zeros(n, bool)) for k in boxes}
    passes = [range(frame, n)]
    if backward and frame > 0:
        passes.append(range(frame, -1, -1))
    for order in passes:
        trackers, last = {}, {}
        for i, t in enumerate(order):
            img = cv2.cvtColor(frames.get(t), cv2.COLOR_RGB2BGR)
            for k, box in boxes.items():
                t0 = time.perf_counter()
                if i == 0:
                    trackers[k] = cv2.TrackerCSRT.create()
                    trackers[k].init(img, tuple(int(v) for v in box))
                    ok, b = True, box
                else:
                    ok, b = trackers[k].update(img)
                out[k].seconds += time.perf_counter() - t0
                if ok:
                    last[k] = tuple(float(v) for v in b)
                out[k].boxes[t] = last[k]
                out[k].failed[t] = not ok
    return out


# ---------------------------------------------------------------------------------- mcflow
def mcflow_missing() -> str | None:
    """None when camera and tracker import, else 'ImportError: ...' (what is missing)."""
    try:
        from mcflow.vision.camera import estimate_camera  # noqa: F401
        from mcflow.vision.tracker import track_features  # noqa: F401
    except ImportError as e:
        return f"{type(e).__name__}: {e}"
    return None


@dataclass
class McflowRun:
    """What one mcflow run gave: per-feature centroids (T, 2), occluded flags, image contours per
    frame, depth codes, the camera, timings (s); ``error`` set when it could not run."""

    error: str | None = None
    notes: list[str] = field(default_factory=list)
    homographies: np.ndarray | None = None
    centroids: dict[str, np.ndarray] = field(default_factory=dict)
    occluded: dict[str, np.ndarray] = field(default_factory=dict)
    lost: dict[str, np.ndarray] = field(default_factory=dict)
    scales: dict[str, np.ndarray] = field(default_factory=dict)
    contours: dict[str, list[np.ndarray]] = field(default_factory=dict)
    depth: dict[str, int] | None = None
    seconds: dict[str, float] = field(default_factory=dict)


def run_mcflow(frames, outlines: dict[str, np.ndarray], frame: int = 0, *, depth: bool = True,
               exclude_outlines: bool = True, contours: bool = True, parents: dict | None = None,
               flow: bool = False) -> McflowRun:
    """camera -> track_clip (shrink-wrap, track, occlusion evidence, depth order), exactly what the
    graph's `camera` and `track` nodes run; never raises: a missing piece or a failure is reported
    in ``error``/``notes``. ``contours``: also keep every frame's image contour (for IoU).
    ``depth`` is kept for callers; track_clip always orders depth. ``parents``: {part: parent}.
    ``flow``: the dense-flow measurement on (track_clip's ``flow``)."""
    res = McflowRun()
    missing = mcflow_missing()
    if missing:
        res.error = f"not available ({missing})"
        return res
    from mcflow.vision.camera import estimate_camera, outline_exclusion
    from mcflow.vision.pipeline import track_clip

    try:
        t0 = time.perf_counter()
        kw = {}
        if exclude_outlines:
            h, w = np.asarray(frames.get(frame)).shape[:2]
            kw["exclude"] = outline_exclusion(outlines, frame, (w, h))
        cam = estimate_camera(frames, reference=0, **kw)
        res.homographies = np.asarray(cam.homographies, np.float64)
        t1 = time.perf_counter()
        result = track_clip(frames, res.homographies, outlines, frame, parents=parents, flow=flow)
        res.seconds = {"camera": t1 - t0, "track+depth": time.perf_counter() - t1}
    except Exception as e:  # noqa: BLE001 (a benchmark reports a crash instead of dying with it)
        res.error = f"failed ({type(e).__name__}: {e})"
        res.notes.append(traceback.format_exc(limit=4))
        return res
    for name, tr in result.features.items():
        res.centroids[name] = np.asarray(tr.centroid(res.homographies), np.float64)
        res.occluded[name] = np.asarray(tr.occluded, bool)
        res.scales[name] = np.asarray(tr.lcat[:, 0], np.float64)
        res.lost[name] = np.asarray(getattr(tr, "lost", None) if getattr(tr, "lost", None) is not None
                                    else np.zeros(len(tr.occluded), bool), bool)
        if contours:
            res.contours[name] = [np.asarray(tr.contour(t, res.homographies[t]), np.float64)
                                  for t in range(len(frames))]
    if depth:
        from mcflow.depth.graph import order_features

        res.depth = dict(order_features(result.evidence, list(result.features))[0].codes)
    res.seconds["total"] = sum(res.seconds.values())
    return res


def fmt(v, spec: str = ".1f") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return format(v, spec)


def format_table(header: list[str], rows: list[list[str]]) -> str:
    """Fixed-width text table: first column left-aligned, the others right-aligned."""
    cols = list(zip(header, *rows))
    widths = [max(len(str(c)) for c in col) for col in cols]
    lines = []
    for r in [header, *rows]:
        cells = [str(r[0]).ljust(widths[0])] + [str(c).rjust(w) for c, w in zip(r[1:], widths[1:])]
        lines.append("  ".join(cells))
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def jsonable(obj):
    """numpy values -> plain Python; NaN/inf -> None (strict JSON)."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj


def write_json(path: Path, obj) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(jsonable(obj), indent=1, allow_nan=False) + "\n")
    return path
