"""The H-filter (paper Eq. 3) on constructed smooth sections with known terms and overlaps."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mcflow.cues import overlap as overlap_mod
from mcflow.cues.hfilter import h_filter, section_terms, select_sections
from mcflow.cues.overlap import overlap_area
from mcflow.cues.model import SectionSet, Selection, SmoothSection

K = 64
W = 8.0
ONLY_SPEED = {"alpha": 1.0, "beta": 0.0, "gamma": 0.0, "delta": 0.0, "zeta": 0.0, "w": W, "lower_bound": 0.0}
DEFAULTS = {"alpha": 1.0, "beta": 0.05, "gamma": 0.2, "delta": 0.01, "zeta": 10.0, "w": W, "lower_bound": 0.0}


def section(points, t0, t1, *, s=None, curvature=0.0, hull_dist=0.0, trail=0) -> SmoothSection:
    """A section whose curve G is the polyline ``points`` resampled evenly by arc length to K
    points, moving along it with g = ``s`` (linear in time by default)."""
    pts = np.asarray(points, np.float64)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    at = np.linspace(0.0, arc[-1], K)
    curve = np.stack([np.interp(at, arc, pts[:, 0]), np.interp(at, arc, pts[:, 1])], 1)
    n = t1 - t0 + 1
    s = np.linspace(0.0, 1.0, n) if s is None else np.asarray(s, np.float64)
    u = np.linspace(0.0, 1.0, K)
    data = np.stack([np.interp(s, u, curve[:, 0]), np.interp(s, u, curve[:, 1])], 1)
    return SmoothSection(
        feature="ball", trail=trail, kind="parabola", params=np.zeros(6), t0=t0, t1=t1, points=data,
        curve=curve, s=s, curvature=np.broadcast_to(np.asarray(curvature, np.float64), (n,)).copy(),
        hull_dist=np.broadcast_to(np.asarray(hull_dist, np.float64), (n,)).copy(), residual=0.0,
    )  # fmt: skip


def line(x, y, length, t0, t1, angle=0.0, **kw) -> SmoothSection:
    d = np.array([math.cos(angle), math.sin(angle)])
    p = np.array([x, y], np.float64)
    return section([p, p + length * d], t0, t1, **kw)


def lens(d: float, w: float) -> float:
    """Area of the intersection of two discs of diameter w whose centres are d apart."""
    r = w / 2
    return 2 * r * r * math.acos(d / (2 * r)) - (d / 2) * math.sqrt(4 * r * r - d * d)


def test_section_terms():
    x = line(10, 20, 100.0, 0, 20, curvature=np.linspace(0.0, 0.1, 21), hull_dist=np.linspace(0.0, 4.0, 21))
    v, length, d, rho = section_terms(x)
    assert length == pytest.approx(100.0)
    assert v == pytest.approx(5.0)  # 100 px over 20 frames
    assert d == pytest.approx(2.0)
    assert rho == pytest.approx(0.05)


@pytest.mark.parametrize(
    "term, weights, worse, better, gains",
    [
        # same length, half the duration: v = 10 vs 5 px/frame
        ("alpha", ONLY_SPEED, {}, {"t1": 10}, (10.0, 5.0)),
        # same speed 5 px/frame, 150 vs 100 px
        ("beta", {**ONLY_SPEED, "alpha": 0.0, "beta": 1.0}, {}, {"length": 150.0, "t1": 30}, (150.0, 100.0)),
        # on the hull vs 10 px inside it
        ("gamma", {**ONLY_SPEED, "gamma": 0.2}, {"hull_dist": 10.0}, {}, (5.0, 3.0)),
        # boundary curvature 0.05 vs 0.01 per px
        ("zeta", {**ONLY_SPEED, "zeta": 10.0}, {"curvature": 0.01}, {"curvature": 0.05}, (5.5, 5.1)),
    ],
)
def test_each_term_prefers_its_section(term, weights, worse, better, gains):
    def make(y, opts):
        opts = {"length": 100.0, "t1": 20, **opts}
        return line(10.0, y, opts.pop("length"), 0, opts.pop("t1"), **opts)

    # the preferred one comes second in the input so that tie-breaking cannot explain the order
    sections = [make(20.0, worse), make(300.0, better)]
    picked = h_filter(sections, **weights)
    assert [i for i, _ in picked] == [1, 0], term
    assert [g for _, g in picked] == pytest.approx(gains)


def test_overlapping_twin_is_rejected_others_kept():
    a = line(10.0, 50.0, 100.0, 0, 20)
    twin = line(10.0, 51.0, 100.0, 0, 20)  # same curve and times, 1 px off
    far = line(10.0, 250.0, 100.0, 0, 20)
    later = line(10.0, 50.0, 100.0, 30, 50)  # same place, disjoint times
    sections = [a, twin, far, later]
    assert overlap_area(a, far, W) == 0.0
    assert overlap_area(a, later, W) == 0.0
    ov = overlap_area(a, twin, W)
    assert ov == pytest.approx(100.0 * (W - 1.0) + lens(1.0, W), rel=0.01)

    picked = h_filter(sections, **{**ONLY_SPEED, "delta": 1.0})
    assert [i for i, _ in picked] == [0, 2, 3]  # a wins the tie with its twin by index
    assert [g for _, g in picked] == pytest.approx([5.0, 5.0, 5.0])
    # without the penalty the twin is taken too, and with a small one it comes last
    assert [i for i, _ in h_filter(sections, **ONLY_SPEED)] == [0, 1, 2, 3]
    picked = h_filter(sections, **{**ONLY_SPEED, "delta": 0.001})
    assert [i for i, _ in picked] == [0, 2, 3, 1]
    assert picked[-1][1] == pytest.approx(5.0 - 0.001 * ov)


def test_negative_delta_attracts_overlap():
    a = line(10.0, 50.0, 100.0, 0, 20)
    twin = line(10.0, 51.0, 100.0, 0, 20)
    far = line(10.0, 250.0, 100.0, 0, 16)  # faster (6.25 px/frame) than the twin alone
    picked = h_filter([a, far, twin], **{**ONLY_SPEED, "delta": -0.01})
    ov = overlap_area(twin, a, W)
    assert [i for i, _ in picked] == [1, 0, 2]
    assert [g for _, g in picked] == pytest.approx([6.25, 5.0, 5.0 + 0.01 * ov])


@pytest.mark.parametrize("angle", [0.0, math.radians(30), math.radians(45), math.radians(77)])
def test_overlap_of_identical_lines_is_the_stroke_area(angle):
    a = line(13.3, 27.9, 120.0, 5, 25, angle=angle)
    b = line(13.3, 27.9, 120.0, 5, 25, angle=angle)
    assert overlap_area(a, b, W) == pytest.approx(120.0 * W + math.pi * W * W / 4, rel=0.02)


@pytest.mark.parametrize("d", [2.0, 3.0, 5.0])
@pytest.mark.parametrize("angle", [0.0, math.radians(60)])
def test_overlap_of_parallel_lines(d, angle):
    n = np.array([-math.sin(angle), math.cos(angle)])
    a = line(40.0, 30.0, 150.0, 0, 30, angle=angle)
    b = line(40.0 + d * n[0], 30.0 + d * n[1], 150.0, 0, 30, angle=angle)
    ov = overlap_area(a, b, W)
    assert ov == pytest.approx(150.0 * (W - d), rel=0.05)
    # exactly: the band between the lines plus half a lens at either end
    assert ov == pytest.approx(150.0 * (W - d) + lens(d, W), rel=0.01)


def test_overlap_only_over_shared_frames():
    a = line(0.0, 0.0, 100.0, 0, 20)  # 5 px/frame along x
    assert overlap_area(a, line(0.0, 0.0, 100.0, 21, 40), W) == 0.0
    # a second pass over the same path 10 frames later shares frames 10..20, i.e. x in 50..100
    # for a but x in 0..50 for b: the strokes meet only in the disc at x = 50
    b = line(0.0, 0.0, 100.0, 10, 30)
    assert overlap_area(a, b, W) == pytest.approx(math.pi * W * W / 4, rel=0.05)
    # the same times but b slower at first (g held at 0 until frame 20): b sits at x = 0 during
    # frames 10..20 while a is at x >= 50: no overlap
    hold = np.concatenate([np.zeros(11), np.linspace(0.0, 1.0, 11)[1:]])
    assert overlap_area(a, line(0.0, 0.0, 100.0, 10, 30, s=hold), W) == 0.0
    # one shared frame, same point: the lens of two coincident discs
    c = line(100.0, 0.0, 60.0, 20, 30, angle=1.0)
    assert overlap_area(a, c, W) == pytest.approx(math.pi * W * W / 4, rel=0.05)
    d = line(103.0, 0.0, 60.0, 20, 30, angle=-1.0)
    assert overlap_area(a, d, W) == pytest.approx(lens(3.0, W), rel=0.05)


def test_overlap_rejects_bad_width():
    a = line(0.0, 0.0, 10.0, 0, 5)
    with pytest.raises(ValueError, match="w must be > 0"):
        overlap_area(a, a, 0.0)
    with pytest.raises(ValueError, match="w must be > 0"):
        h_filter([a], **{**ONLY_SPEED, "w": -1.0})


def test_lower_bound_stops_selection():
    sections = [line(10.0, 40.0 * i, 100.0, 0, t1) for i, t1 in enumerate((10, 20, 50))]  # 10, 5, 2
    assert [g for _, g in h_filter(sections, **ONLY_SPEED)] == pytest.approx([10.0, 5.0, 2.0])
    picked = h_filter(sections, **{**ONLY_SPEED, "lower_bound": 4.0})
    assert [(i, round(g, 9)) for i, g in picked] == [(0, 10.0), (1, 5.0)]
    assert h_filter(sections, **{**ONLY_SPEED, "lower_bound": 11.0}) == []
    # the bound also applies after the overlap penalty: a twin falls from 5 to below 4
    twin = line(10.0, 41.0, 100.0, 0, 20)
    picked = h_filter([*sections, twin], **{**ONLY_SPEED, "delta": 0.01, "lower_bound": 4.0})
    assert [i for i, _ in picked] == [0, 1]


def test_max_count():
    sections = [line(10.0, 40.0 * i, 100.0, 0, t1) for i, t1 in enumerate((50, 10, 20))]
    assert [i for i, _ in h_filter(sections, **ONLY_SPEED, max_count=2)] == [1, 2]
    assert h_filter(sections, **ONLY_SPEED, max_count=0) == []
    assert len(h_filter(sections, **ONLY_SPEED, max_count=10)) == 3
    assert h_filter([], **ONLY_SPEED) == []


def crowd(seed: int, n: int) -> list[SmoothSection]:
    """Random bent strokes in a small box so that many co-exist and overlap."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        p = rng.uniform(0.0, 60.0, (3, 2))
        t0 = int(rng.integers(0, 40))
        t1 = t0 + int(rng.integers(2, 25))
        s = np.sort(rng.uniform(0.0, 1.0, t1 - t0 + 1))
        s[0], s[-1] = 0.0, 1.0
        out.append(section(p, t0, t1, s=s, curvature=rng.uniform(0, 0.1), hull_dist=rng.uniform(0, 5), trail=i))
    return out


def reference_filter(sections, alpha, beta, gamma, delta, zeta, w, lower_bound):
    """Eq. (3) evaluated literally: every step recomputes omega against all chosen sections."""
    base = []
    for x in sections:
        v, length, d, rho = section_terms(x)
        base.append(alpha * v + beta * length - gamma * d + zeta * rho)
    chosen, out = [], []
    while len(chosen) < len(sections):
        best, best_i = -math.inf, None
        for i in range(len(sections)):
            if i in chosen:
                continue
            omega = max((overlap_area(sections[i], sections[y], w) for y in chosen), default=0.0)
            g = base[i] - delta * omega
            if g > best:
                best, best_i = g, i
        if best < lower_bound:
            break
        chosen.append(best_i)
        out.append((best_i, best))
    return out


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("delta", [0.01, -0.002])
def test_matches_literal_evaluation(seed, delta):
    sections = crowd(seed, 24)
    weights = {**DEFAULTS, "delta": delta, "lower_bound": 3.0}
    expected = reference_filter(sections, **weights)
    picked = h_filter(sections, **weights)
    assert 0 < len(picked) < len(sections) or delta < 0
    assert [i for i, _ in picked] == [i for i, _ in expected]
    assert [g for _, g in picked] == pytest.approx([g for _, g in expected], abs=1e-6)


def test_deterministic_and_ties_by_index():
    sections = crowd(3, 30)
    assert h_filter(sections, **DEFAULTS) == h_filter(sections, **DEFAULTS)
    same = [line(10.0, 100.0 * i, 100.0, 0, 20) for i in range(4)]
    assert h_filter(same, **ONLY_SPEED) == [(0, 5.0), (1, 5.0), (2, 5.0), (3, 5.0)]


def test_select_sections_packages_the_choice():
    sections = [line(10.0, 40.0 * i, 100.0, 0, t1) for i, t1 in enumerate((50, 10, 20))]
    sel = select_sections(SectionSet(frames=60, sections=tuple(sections)), **ONLY_SPEED, max_count=2)
    assert isinstance(sel, Selection)
    assert sel.frames == 60
    assert sel.index == (1, 2)
    assert sel.sections == (sections[1], sections[2])
    assert sel.gains == pytest.approx((10.0, 5.0))


coord = st.floats(0.0, 40.0, allow_nan=False)


@st.composite
def strokes(draw):
    p = [(draw(coord), draw(coord)) for _ in range(draw(st.integers(2, 3)))]
    if math.dist(p[0], p[-1]) < 0.5:
        p[-1] = (p[-1][0] + 1.0, p[-1][1])
    t0 = draw(st.integers(0, 10))
    return section(p, t0, t0 + draw(st.integers(1, 12)))


@settings(max_examples=60, deadline=None)
@given(a=strokes(), b=strokes(), w=st.floats(1.0, 12.0))
def test_overlap_is_symmetric_and_bounded(a, b, w):
    ov = overlap_area(a, b, w)
    assert ov == overlap_area(b, a, w)
    area_a, area_b = overlap_area(a, a, w), overlap_area(b, b, w)
    assert 0.0 <= ov <= min(area_a, area_b) + 1e-6
    # a stroke's self-overlap is its area: within the bounds of its polyline's thick band
    length = float(np.linalg.norm(np.diff(a.curve, axis=0), axis=1).sum())
    assert area_a <= (length * w + math.pi * w * w / 4) * 1.05
    assert area_a >= math.pi * w * w / 4 * 0.95


def long_crowd(seed: int, n: int) -> list[SmoothSection]:
    """Long and short sections mixed: zig-zag strokes up to thousands of px long, living up to
    300 frames, among short ones, in a 200 px box, spread over 600 frames."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        long = i % 4 == 0
        p = rng.uniform(0.0, 200.0, (int(rng.integers(12, 40)) if long else 3, 2))
        t0 = int(rng.integers(0, 600))
        t1 = t0 + (int(rng.integers(100, 300)) if long else int(rng.integers(2, 25)))
        s = np.sort(rng.uniform(0.0, 1.0, t1 - t0 + 1))
        s[0], s[-1] = 0.0, 1.0
        out.append(section(p, t0, t1, s=s, curvature=rng.uniform(0, 0.1), hull_dist=rng.uniform(0, 5), trail=i))
    return out


@pytest.mark.parametrize("delta", [0.01, -0.002])
def test_long_sections_match_literal_evaluation(delta):
    sections = long_crowd(5, 28)
    weights = {**DEFAULTS, "delta": delta, "lower_bound": 3.0}
    expected = reference_filter(sections, **weights)
    picked = h_filter(sections, **weights)
    assert [i for i, _ in picked] == [i for i, _ in expected]
    assert [g for _, g in picked] == pytest.approx([g for _, g in expected], abs=1e-6)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_proximity_by_tree_and_by_table_agree(seed, monkeypatch):
    """Long strokes are tested for proximity with a k-d tree, short ones with a distance table:
    the two give the same selection, bit for bit."""
    sections = long_crowd(seed, 60)
    weights = {**DEFAULTS, "delta": 0.05, "w": 12.0, "lower_bound": 1.0}
    monkeypatch.setattr(overlap_mod, "DENSE_PAIRS", 1 << 62)
    table = h_filter(sections, **weights)
    monkeypatch.setattr(overlap_mod, "DENSE_PAIRS", 0)
    tree = h_filter(sections, **weights)
    assert table == tree and len(tree) > 5


def test_overlap_of_very_long_strokes_stays_small_in_memory(monkeypatch):
    """Two strokes some 50,000 px long whose boxes overlap over 300 shared frames but which stay
    100 px apart: a zig-zag inside a square and a loop round it, wound 30 times. A table of their
    disc centres' distances would hold some 10^8 entries (gigabytes); the tree answers without."""
    zig = np.stack([np.tile([0.0, 200.0], 120), np.tile(np.linspace(0.0, 200.0, 120), 2)], 1)
    loop = np.tile([[-100.0, -100.0], [300.0, -100.0], [300.0, 300.0], [-100.0, 300.0]], (30, 1))
    a, b = section(zig, 0, 300), section(loop, 0, 300)
    dense = [replace(x, curve=np.asarray(pts, np.float64)) for x, pts in ((a, zig), (b, loop))]
    seen = []
    apart = overlap_mod.apart
    monkeypatch.setattr(overlap_mod, "apart", lambda p, q, reach: seen.append((len(p) * len(q), apart(p, q, reach)))
                        or seen[-1][1])
    assert overlap_area(dense[0], dense[1], 12.0) == 0.0
    # the boxes overlap, so proximity decided it: by the tree, over far more pairs than a table holds
    assert len(seen) == 1 and seen[0][0] > 1000 * overlap_mod.DENSE_PAIRS and seen[0][1] is True
    lengths = [np.linalg.norm(np.diff(x.curve, axis=0), axis=1).sum() for x in dense]
    assert min(lengths) > 40_000

