"""The occluder template and the occlusion buffer (paper Sec. 4.3), on small exact pictures."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from mcflow.vision.canvas import Canvas
from mcflow.vision.occlusion_buffer import OcclusionBuffer, SparseMask
from mcflow.vision.occluders import between, extend, grow_by_colour, occluder_template, smooth, stays_put

H, W = 120, 200
POST = np.s_[:, 96:108]          # a vertical post, 12 px wide
INNER = np.s_[:, 97:107]         # without its edge columns, which the comparison blur mixes with the ground


def _world(seed: int = 0) -> np.ndarray:
    """Green noisy ground with a grey post (the plate)."""
    rng = np.random.default_rng(seed)
    img = np.empty((H, W, 3), np.uint8)
    img[...] = (60, 120, 50)
    img = np.clip(img + rng.normal(0, 4, img.shape), 0, 255).astype(np.uint8)
    img[POST] = np.clip(np.array([170, 168, 160]) + rng.normal(0, 3, img[POST].shape), 0, 255).astype(np.uint8)
    return img


def _disc(cx: float, cy: float, r: float) -> np.ndarray:
    ys, xs = np.mgrid[0:H, 0:W]
    return (xs - cx) ** 2 + (ys - cy) ** 2 <= r * r


def _frame_with_ball(plate: np.ndarray, ball: np.ndarray) -> np.ndarray:
    """The ball (red) over the plate, behind the post."""
    out = plate.copy()
    behind = ball.copy()
    behind[POST] = False
    out[behind] = (200, 40, 30)
    return out


def test_the_post_across_a_ball_is_the_template_and_nothing_else():
    plate = _world()
    ball = _disc(102, 60, 22)
    frame = _frame_with_ball(plate, ball)
    tmpl = occluder_template(frame, plate, ball, tolerance=20, band=3)
    post, inner = np.zeros((H, W), bool), np.zeros((H, W), bool)
    post[POST], inner[INNER] = True, True
    # the post inside the ball is found, and followed beyond the ball (to the edge of its path)
    assert tmpl[ball & inner].all()
    assert tmpl[30:90][inner[30:90]].all()
    # nothing but the post: the ball's own pixels and the ground around are never in front
    assert not tmpl[~post].any()


def test_a_region_larger_than_its_feature_puts_background_in_front_only_where_nothing_moved():
    plate = _world()
    ball = _disc(60, 60, 16)                 # no post here
    frame = _frame_with_ball(plate, ball)
    region = _disc(60, 60, 28)               # the tracked region: 12 px too large all round
    # without knowing where things moved, the loose band reads as "in front" ...
    assert occluder_template(frame, plate, region, tolerance=20, band=3).any()
    # ... knowing it (the ball rolled along y = 60 from x = 20 to 110), only what it never crossed
    seen = np.zeros((H, W), bool)
    for cx in range(20, 110, 4):
        seen |= _disc(cx, 60, 16)
    tmpl = occluder_template(frame, plate, region, tolerance=20, band=3, seen=seen)
    assert not (tmpl & seen).any() and not tmpl[50:70].any()


def test_what_stays_put_is_in_front_and_what_moves_with_the_feature_is_not():
    post = np.zeros((H, W), bool)
    post[40:80, 96:108] = True
    gap = np.zeros((H, W), bool)
    gap[50:60, 30:50] = True                 # background seen through the feature, 20 px wide
    moved = np.roll(gap, 8, axis=1)          # at t' the feature has moved 8 px to the right
    at_t, at_u = post | gap, post | moved
    world = np.eye(3)                        # a static camera
    along = np.array([[1, 0, 8.0], [0, 1, 0], [0, 0, 1]])
    kept = stays_put(at_t, at_u, world, along)
    assert np.array_equal(kept, post)
    # nothing found at t' at all: nothing is confirmed
    assert not stays_put(at_t, np.zeros((H, W), bool), world, along).any()
    assert not stays_put(np.zeros((H, W), bool), at_u, world, along).any()


def test_a_pixel_is_between_what_moved_when_it_moved_on_both_sides():
    seen = np.zeros((20, 40), bool)
    seen[:, :10] = True
    mask = np.zeros((20, 40), bool)
    mask[10, 15] = mask[10, 39] = True
    right = np.array([1.0, 0.0])
    assert not between(mask, seen, right, 30).any()
    seen[:, 30:] = True
    got = between(mask, seen, right, 30)
    assert got[10, 15] and not got[10, 39]       # nothing lies beyond x = 39 (the picture ends)
    assert not between(mask, seen, right, 10).any()   # 15 is 6 px from one side, 15 from the other
    assert not between(mask, seen, np.array([0.0, 0.0]), 30).any()


def test_a_known_occluder_is_followed_where_the_region_covers_more_of_it():
    """The ball bounces by the post's foot as it leaves it: nothing moved beyond the foot, so no
    template seed is there, but the post above it is known (the buffer) and the region covers more
    of it: that much more is in front too, and nothing else."""
    plate = _world()
    ball = _disc(114, 96, 16)                # the ball's left part behind the post's foot
    frame = _frame_with_ball(plate, ball)
    seen = np.zeros((H, W), bool)
    for cy in range(10, 100, 4):            # it came down the right of the post, never left of it
        seen |= _disc(114, cy, 16)
    seen[POST] = False                       # the post itself never changed
    held = np.zeros((H, W), bool)
    held[20:84, 97:107] = True               # what earlier frames found of the post, down to the region
    assert not occluder_template(frame, plate, ball, tolerance=20, band=1, seen=seen).any()
    more = extend(held, frame, plate, ball, tolerance=20, band=1, seen=seen)
    post, inner = np.zeros((H, W), bool), np.zeros((H, W), bool)
    post[POST], inner[INNER] = True, True
    assert more[ball & inner & ~held].all()
    assert not (more & held).any() and not more[~post].any()
    # nothing known nearby, or nothing of it under the region: nothing more
    far = np.zeros((H, W), bool)
    far[:10, 10:20] = True
    assert not extend(far, frame, plate, ball, tolerance=20, band=1, seen=seen).any()
    off = _disc(150, 96, 16)
    assert not extend(held, _frame_with_ball(plate, off), plate, off, tolerance=20, band=1, seen=seen).any()


def test_growth_follows_colour_and_takes_what_it_is_allowed():
    img = smooth(_world())
    seed = np.zeros((H, W), bool)
    seed[55:65, 99:105] = True
    free = np.ones((H, W), bool)
    grown = grow_by_colour(seed, img, free, tolerance=20, steps=40)
    post, inner = np.zeros((H, W), bool), np.zeros((H, W), bool)
    post[POST], inner[INNER] = True, True
    assert grown[20:100][inner[20:100]].all() and not grown[~post].any()
    # growth never goes where it is not allowed
    blocked = free.copy()
    blocked[40] = False
    assert not grow_by_colour(seed, img, blocked, tolerance=20, steps=40)[:40].any()


def test_the_buffer_remembers_until_the_colour_changes():
    plate = _world()
    hom = np.repeat(np.eye(3)[None], 4, axis=0)
    buf = OcclusionBuffer(Canvas(hom, (W, H)), tolerance=20)
    tmpl = np.zeros((H, W), bool)
    tmpl[50:70, 96:108] = True
    assert np.array_equal(buf.update(0, plate, tmpl), tmpl)
    # nothing new found, nothing changed: still there
    assert np.array_equal(buf.update(1, plate, np.zeros((H, W), bool)), tmpl)
    # something passes in front of half of it: that half is forgotten, for good
    moved = plate.copy()
    moved[50:60, 90:110] = (0, 0, 255)
    held = buf.update(2, moved, np.zeros((H, W), bool))
    assert not held[50:60].any() and held[62:70, 96:108].all()   # (the blur reaches 2 px)
    assert not buf.update(3, plate, np.zeros((H, W), bool))[50:60].any()


def test_the_buffer_stays_on_the_world_under_a_panning_camera():
    # frame t shows the world shifted left by 3t px: image x = world x - 3t
    hom = np.stack([np.array([[1, 0, 3.0 * t], [0, 1, 0], [0, 0, 1]]) for t in range(5)])
    world = np.zeros((H, W + 20, 3), np.uint8)
    world[..., 1] = np.arange(W + 20)[None, :] % 256
    buf = OcclusionBuffer(Canvas(hom, (W, H)), tolerance=20)
    tmpl = np.zeros((H, W), bool)
    tmpl[40:60, 100:110] = True
    buf.update(0, world[:, :W], tmpl)
    for t in range(1, 5):
        held = buf.update(t, world[:, 3 * t:3 * t + W], np.zeros((H, W), bool))
        want = np.zeros((H, W), bool)
        want[40:60, 100 - 3 * t:110 - 3 * t] = True
        assert np.array_equal(held, want), t


@settings(max_examples=60, deadline=None)
@given(arrays(np.bool_, st.tuples(st.integers(1, 40), st.integers(1, 40))))
def test_a_sparse_mask_gives_back_its_mask(mask):
    got = SparseMask.of(mask).full((mask.shape[1], mask.shape[0]))
    assert np.array_equal(got, mask)


def test_the_occlusion_picture_shows_frames_where_something_was_in_front():
    from mcflow.vision.occlusion_buffer import OcclusionSet
    from mcflow.vision.occlusion_picture import TILE_WIDTH, occlusion_montage, pick_frames

    n = 12
    empty = SparseMask.of(np.zeros((H, W), bool))
    post = np.zeros((H, W), bool)
    post[POST] = True
    found = SparseMask.of(post)
    front = tuple(found if 4 <= t < 8 else empty for t in range(n))
    occ = OcclusionSet(W, H, {"ball": front}, {"ball": front})
    assert pick_frames(occ, 2) == [4, 7] and pick_frames(occ, 10) == [4, 5, 6, 7]

    class Clip:
        def get(self, t):
            return _world(t)

    img = occlusion_montage(Clip(), Clip(), occ, [4, 7])
    rows = round(H * TILE_WIDTH / W)
    assert img.shape == (2 * rows, 3 * TILE_WIDTH, 3)
    # the third tile shows the post tinted blue; the first, the frame as it is
    third = img[:rows, 2 * TILE_WIDTH:]
    x = int(102 * TILE_WIDTH / W)
    assert third[rows // 2, x, 2] > third[rows // 2, x, 0] + 40
    assert abs(int(img[rows // 2, x, 2]) - int(img[rows // 2, x, 0])) < 30


def test_the_texture_behind_an_occluder_comes_from_frames_where_it_shows():
    from mcflow.vision.lcat import lcat_matrix
    from mcflow.vision.retexture import retexture

    rng = np.random.default_rng(1)
    texture = rng.integers(0, 256, (40, 40, 3), dtype=np.uint8)     # the feature, 40x40 px

    def at(t):              # the feature at x = 20 + 3t, y = 40; nothing else in the frame
        img = np.zeros((H, W, 3), np.uint8)
        img[40:80, 20 + 3 * t:60 + 3 * t] = texture
        return img

    class Feature:
        def __len__(self):
            return 10

        def matrix(self, t):
            return lcat_matrix(1.0, 0.0, 3.0 * t, 0.0)

    occluder = np.zeros((H, W), bool)
    occluder[:, 50:56] = True                                      # a static post
    t = 4                                                           # the feature spans x = 32..71
    want = occluder & (at(t).any(axis=2))

    def usable(k):
        m = np.zeros((H, W), bool)
        m[40:80, 20 + 3 * k:60 + 3 * k] = True
        return m & ~occluder

    hom = np.repeat(np.eye(3)[None], 10, axis=0)
    got = retexture(t, want, at(t), Feature(), hom, at, usable, reach=4)
    ys, xs = np.nonzero(want)
    np.testing.assert_array_equal(got, at(t)[ys, xs])              # exactly the feature's own pixels
    # nothing shows them within reach: inpainted, not left black
    far = retexture(t, want, at(t), Feature(), hom, at, lambda k: np.zeros((H, W), bool), reach=4)
    assert far.shape == (len(xs), 3)
