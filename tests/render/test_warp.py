"""Warp meshes (paper Sec. 4.2): a cell drawn on a moved grid, against exact expectations."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from mcflow.render.cells import Cell, composite_cells, matte
from mcflow.render.composite import premultiply
from mcflow.render.warp import WarpMesh, grid


def _cell(w: int = 60, h: int = 40, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    rgba = np.zeros((h, w, 4), np.uint8)
    rgba[1:-1, 1:-1, :3] = rng.integers(0, 256, (h - 2, w - 2, 3))
    rgba[1:-1, 1:-1, 3] = 255
    return premultiply(rgba)


def _paste(size, got) -> np.ndarray:
    w, h = size
    out = np.zeros((h, w, 4), np.uint8)
    if got is not None:
        x0, y0, rgba = got
        out[y0:y0 + rgba.shape[0], x0:x0 + rgba.shape[1]] = rgba
    return out


def test_the_grid_covers_the_cell_edge_to_edge():
    verts, tris = grid(10, 7, 4.0)
    assert verts[:, 0].min() == -0.5 and verts[:, 0].max() == 9.5
    assert verts[:, 1].min() == -0.5 and verts[:, 1].max() == 6.5
    assert np.max(np.diff(np.unique(verts[:, 0]))) <= 4.0 and np.max(np.diff(np.unique(verts[:, 1]))) <= 4.0
    a, b, c = verts[tris[:, 0]], verts[tris[:, 1]], verts[tris[:, 2]]
    area = 0.5 * np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    assert area.sum() == pytest.approx(10 * 7)


def test_an_unmoved_or_shifted_mesh_draws_the_cell_exactly(ctx):
    cell = _cell()
    mesh = WarpMesh(320, 240, ctx=ctx)
    try:
        ref = np.zeros((240, 320, 4), np.uint8)
        ref[50:90, 100:160] = cell
        assert np.array_equal(_paste((320, 240), mesh.draw(cell, lambda p: p, origin=(100, 50))), ref)
        shifted = np.zeros_like(ref)
        shifted[55:95, 113:173] = cell
        got = _paste((320, 240), mesh.draw(cell, lambda p: p + (13.0, 5.0), origin=(100, 50)))
        assert np.array_equal(got, shifted)
        assert mesh.draw(cell, lambda p: p + 1000.0, origin=(100, 50)) is None
        with pytest.raises(ValueError, match="non-finite"):
            mesh.draw(cell, lambda p: p * np.nan, origin=(100, 50))
    finally:
        mesh.release()


@pytest.mark.parametrize("step", [2.0, 4.0])
def test_a_warped_disc_matches_the_analytic_deformation(ctx, step):
    # a disc cell squashed across x and stretched along it about its centre: its outline is the
    # analytic ellipse within half a pixel
    size, centre, radius, k = (200, 160), np.array([100.0, 80.0]), 30.0, 1.4
    ang = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    disc = np.c_[centre[0] + radius * np.cos(ang), centre[1] + radius * np.sin(ang)]
    x0, y0, alpha = matte(disc, size)
    colour = np.full(alpha.shape + (3,), 200, np.uint8)
    cell = premultiply(np.concatenate([colour, alpha[..., None]], axis=2))
    mesh = WarpMesh(*size, ctx=ctx)
    try:
        got = _paste(size, mesh.draw(cell, lambda p: centre + (p - centre) * [k, 1 / k], origin=(x0, y0), step=step))
    finally:
        mesh.release()
    ellipse = np.c_[centre[0] + k * radius * np.cos(ang), centre[1] + radius / k * np.sin(ang)]
    ex0, ey0, want = matte(ellipse, size)
    ref = np.zeros(size[::-1], np.uint8)
    ref[ey0:ey0 + want.shape[0], ex0:ex0 + want.shape[1]] = want
    # the area is kept; the outline lies where the analytic one does: the coverage that differs,
    # spread along the outline, is how far it is off on average (px)
    assert got[..., 3].sum() / 255.0 == pytest.approx(np.pi * radius * radius, rel=0.01)
    perimeter = cv2.arcLength(ellipse.astype(np.float32), True)
    off = np.abs(got[..., 3].astype(np.int32) - ref).sum() / 255.0 / perimeter
    assert off <= 0.25, f"the outline is {off:.2f} px off on average"
    assert np.abs(got[..., 3].astype(int) - ref).max() <= 128   # an edge pixel differs, never a whole one


def test_the_compositor_draws_warped_cells_and_keeps_occluders_on_top(ctx):
    h, w = 120, 160
    plate = np.full((h, w, 3), 40, np.uint8)
    frame = plate.copy()
    cell = _cell(30, 20)
    front = np.zeros((20, 30), bool)
    front[5:10, 5:10] = True
    frame[35:40, 55:60] = (250, 0, 0)                # what stands in front of the feature
    c = Cell("ball", 0, 50, 30, cell, front, np.eye(3), np.eye(3))
    mesh = WarpMesh(w, h, ctx=ctx)
    try:
        out = composite_cells(plate, [c], None, frame,
                              warp=lambda cell: mesh.draw(cell.rgba, lambda p: p + (20.0, 0.0), origin=(cell.x0, cell.y0)))
    finally:
        mesh.release()
    assert np.array_equal(out[31:49, 71:99], cell[1:-1, 1:-1, :3])   # moved 20 px right (opaque inside)
    assert np.array_equal(out[35:40, 55:60], frame[35:40, 55:60])  # the occluder stays, not warped
    assert (out[30:50, 50:55] == 40).all()                       # the plate shows where the cell was
