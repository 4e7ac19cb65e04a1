"""Golden frames of the deformation presets (paper Sec. 4.2): a constructed scene (a striped,
spinning ball that falls, bounces on a floor at a known instant and rises, over a textured wall)
composited as the cell compositor does it, the ball's cell and its streaks deformed together.
A diff image is written on failure; MCFLOW_UPDATE_GOLDEN=1 rewrites them."""

from __future__ import annotations


import numpy as np
import pytest

from mcflow.cues.deform import FeatureMotion, frame_mapping
from mcflow.cues.model import Selection, SmoothSection
from mcflow.cues.options import CueStyle, DeformStyle
from mcflow.cues.frame import frame_cues
from mcflow.render.cells import composite_cells, cut_cells, deformed
from mcflow.render.cues import draw_cues
from mcflow.render.layer import CueLayer
from mcflow.render.warp import WarpMesh
from mcflow.keyframes import resolve
from mcflow.presets import load_style
from mcflow.vision.collisions import Collision
from mcflow.vision.tracks import FeatureTrack, TrackSet

from .goldens import check_golden

W, H, T = 200, 140, 21
R = 14.0                   # the ball's radius
FLOOR = 120.0              # the floor's height (y, image pixels)
BOUNCE = 10.0              # the instant the ball touches it
FRAMES = (7, 10, 14)       # falling fast, on the floor, rising
V0, G = 11.0, 1.0          # px/frame up off the floor, px/frame^2 down


def _centre(t):
    """The ball's centre at (fractional) frames ``t``: 7.5 px/frame to the right, falling under
    gravity onto the floor at :data:`BOUNCE` and thrown back up as fast."""
    d = np.abs(np.asarray(t, np.float64) - BOUNCE)
    return np.stack([20.0 + 7.5 * np.asarray(t, np.float64), FLOOR - R - (V0 * d - 0.5 * G * d ** 2)], axis=-1)


def _wall() -> np.ndarray:
    y, x = np.mgrid[0:H, 0:W]
    img = np.stack([60 + 0.3 * x, 70 + 0.4 * y, 90 + 20 * np.sin(x / 7.0) * np.cos(y / 9.0)], axis=-1)
    img[y >= FLOOR] = (150, 140, 120)
    return np.clip(img, 0, 255).astype(np.uint8)


def _frame(wall: np.ndarray, t: int) -> np.ndarray:
    """The wall with the ball drawn at frame t: orange with dark stripes that turn with it."""
    img = wall.copy()
    c = _centre(t)
    y, x = np.mgrid[0:H, 0:W]
    dx, dy = x - c[0], y - c[1]
    inside = dx ** 2 + dy ** 2 <= R ** 2
    phase = np.cos(0.3 * t) * dx + np.sin(0.3 * t) * dy
    ball = np.where((np.floor(phase / 5.0) % 2 == 0)[..., None], [235, 140, 40], [120, 50, 20])
    img[inside] = ball[inside]
    return img


def _tracks() -> TrackSet:
    a = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    c0 = _centre(0)
    ref = (c0 + R * np.stack([np.cos(a), np.sin(a)], 1)).astype(np.float32)
    lcat = np.zeros((T, 4))
    for t in range(T):
        th = 0.3 * t           # the stripes turn with the ball: M = T(c_t - R(th) c_0) R(th)
        rot = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        lcat[t] = (1.0, th, *(_centre(t) - rot @ c0))
    ft = FeatureTrack(name="ball", frame=0, contour_ref=ref, lcat=lcat, confidence=np.ones(T),
                      error=np.zeros(T), occluded=np.zeros(T, bool))
    return TrackSet(fps=24.0, width=W, height=H, homographies=np.tile(np.eye(3), (T, 1, 1)), features={"ball": ft})


def _section(t0: int, t1: int) -> SmoothSection:
    fine = _centre(np.linspace(t0, t1, 400))
    arc = np.r_[0.0, np.cumsum(np.hypot(*np.diff(fine, axis=0).T))]
    u = np.linspace(0.0, arc[-1], 64)
    curve = np.stack([np.interp(u, arc, fine[:, 0]), np.interp(u, arc, fine[:, 1])], 1)
    at = np.interp(np.arange(t0, t1 + 1), np.linspace(t0, t1, 400), arc) / arc[-1]
    n = t1 - t0 + 1
    return SmoothSection(feature="ball", trail=0, kind="parabola", params=np.zeros(6), t0=t0, t1=t1,
                         points=_centre(np.arange(t0, t1 + 1)), curve=curve, s=at, curvature=np.zeros(n),
                         hull_dist=np.zeros(n), residual=0.0)


def _collisions() -> tuple:
    c = _centre(BOUNCE)
    return (Collision(t=BOUNCE, x=float(c[0]), y=float(c[1]), normal=(0.0, -1.0), impact=R,
                      v_in=(7.5, V0), v_out=(7.5, -V0)),)


def _composite(ctx, preset: str, t: int) -> tuple[np.ndarray, np.ndarray]:
    """The frame rebuilt with the preset's deformation and its cues deformed with the ball, and
    the deformed outline (frame pixels)."""
    tracks = _tracks()
    ft = tracks.features["ball"]
    hom = tracks.homographies[t]
    sel = Selection(frames=T, sections=(_section(0, 10), _section(10, 20)), index=(0, 1), gains=(1.0, 1.0))
    style = resolve(load_style(preset), t)
    deform = DeformStyle.from_section(style["deform"])
    wall = _wall()
    frame = _frame(wall, t)
    moved = frame_mapping(ft, hom, t, FeatureMotion.of(ft, _collisions()), deform)
    mesh = WarpMesh(W, H, ctx=ctx)
    try:
        with CueLayer(W, H, ctx=ctx) as layer:
            cues = draw_cues(layer, frame_cues(sel, tracks, t, CueStyle.from_style(style), deform={"ball": moved}),
                             mesh)
        out = composite_cells(wall, cut_cells(frame, tracks, t), cues, frame,
                              warp=lambda cell: deformed(cell, ft.contour(t, hom), moved, mesh))
    finally:
        mesh.release()
    outline = ft.contour(t, hom).astype(np.float64)
    return out, (outline if moved is None else moved(outline))


@pytest.mark.parametrize("preset", ["squash", "bounce", "drag", "inertia"])
def test_golden_frames_of_deformation_presets(ctx, preset, tmp_path):
    shots = [_composite(ctx, preset, t) for t in FRAMES]
    img = np.concatenate([s[0] for s in shots], axis=1)
    check_golden(img, f"deform_{preset}", tmp_path, level=4, share=0.005, worst=48)
    # what the golden frames must show, whatever they are
    outlines = [s[1] for s in shots]
    moved = [float(np.max(np.hypot(*(o - _tracks().features["ball"].contour(t).astype(np.float64)).T)))
             for o, t in zip(outlines, FRAMES)]
    assert max(moved) > 2.0, f"{preset}: the ball is not deformed ({moved})"
    if preset == "bounce":          # on the floor: squashed against it, its edge on the floor
        o = outlines[1]
        assert np.ptp(o[:, 0]) > 1.15 * np.ptp(o[:, 1])
        assert abs(o[:, 1].max() - FLOOR) <= 1.0
    if preset in ("squash", "bounce"):   # falling fast: stretched along the path
        o = outlines[0]
        v = _centre(FRAMES[0] + 0.5) - _centre(FRAMES[0] - 0.5)
        along = (o - o.mean(0)) @ (v / np.hypot(*v))
        assert np.ptp(along) > 2 * R * 1.05
