"""Procedural clips with exact ground truth: :func:`make_scene` and :class:`Scene`.

A frame is the world plane (reference coordinates) warped by the inverse camera homography,
with the features composited on top in image coordinates. Feature coverage is evaluated
analytically per pixel from a signed distance (anti-aliased over one pixel), and colour is
sampled bilinearly from the feature's texture through the same affine map, so the ground truth
(centroid, LCAT, visibility) is exact to well under a pixel. Everything is seeded and rendered on
demand; the world texture is built once, on first use.
"""

from __future__ import annotations

from functools import cache, cached_property
from statistics import NormalDist

import cv2
import numpy as np

from . import post as _post
from .hard import KIND_MODELS
from .motion import camera_path, clip_phase
from .textures import TEX_SCALE, bounding_radius, drawn_outline, feature_texture, hsv_rgb, render_world, shape_sdf
from .truth import Truth

SCENE_KINDS: tuple[str, ...] = tuple(KIND_MODELS)
CAMERAS: tuple[str, ...] = ("static", "pan", "panzoom")

_MOTION, _WORLD, _TEXTURE, _OUTLINE, _NOISE = range(1, 6)   # random streams: SeedSequence([seed, stream])


@cache
def _normal_table() -> np.ndarray:
    """Standard normal quantiles at 2**16 equiprobable levels (float32): indexing it with uniform
    16-bit integers draws Gaussian noise (tails cut at 4.3 sigma) faster than a ziggurat."""
    inv = NormalDist().inv_cdf
    return np.array([inv((k + 0.5) / 65536) for k in range(65536)], np.float32)


def _plain(value):
    """numpy scalars/arrays and tuples -> JSON-able Python values (floats, ints, lists)."""
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    return float(value)


def make_scene(kind: str, *, width: int = 640, height: int = 360, frames: int = 90, fps: float = 30.0,
               seed: int = 0, camera: str = "static", lighting: float = 0.0, noise: float = 0.0,
               post=False, **options) -> Scene:
    """Build a synthetic clip with exact ground truth.

    Parameters
    ----------
    kind : one of :data:`SCENE_KINDS`: ``"bounce"`` (a ball bouncing on a floor), ``"pendulum"``
        (a bob in simple harmonic motion), ``"crossing"`` (two objects whose paths cross, the front
        one occluding the back one); and, hard to track (:mod:`.hard`): ``"twins"``, ``"grow"``, ``"exit"``, ``"parts"``.
    width, height : frame size in pixels (at least 32 each; odd sizes are fine).
    frames, fps : clip length in frames (>= 1) and frame rate (physics is in seconds).
    seed : non-negative integer; drives the world, the feature textures, small variations of the
        motion, the outline jitter and the sensor noise.
    camera : ``"static"``, ``"pan"`` or ``"panzoom"`` (see :func:`motion.camera_path`).
    lighting : amplitude of a smooth global luminance ramp: frame gain goes from 1 to
        ``1 - lighting`` (negative values brighten, and may clip). Must lie in (-1, 1).
    noise : sigma of additive Gaussian sensor noise in 8-bit levels, seeded from (seed, t).
    post : True for a static occluder: a vertical concrete post of the world, in front of every
        feature, that their paths pass behind (its exact mask: :meth:`Scene.occluder_mask`); or
        ``[x, half_width]`` in reference pixels (what ``params`` records).
    **options : kind-specific overrides of the seeded defaults (e.g. ``restitution=0.6`` for
        ``"bounce"``); the resolved values are recorded in ``Scene.params``.

    Returns
    -------
    Scene
        ``make_scene(**scene.params)`` rebuilds an identical scene.
    """
    if kind not in SCENE_KINDS:
        raise ValueError(f"unknown scene kind {kind!r}; expected one of {SCENE_KINDS}")
    if camera not in CAMERAS:
        raise ValueError(f"unknown camera {camera!r}; expected one of {CAMERAS}")
    for name, val, lo in (("width", width, 32), ("height", height, 32), ("frames", frames, 1)):
        if not isinstance(val, (int, np.integer)) or isinstance(val, bool) or val < lo:
            raise ValueError(f"{name} must be an integer >= {lo}, got {val!r}")
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    if not fps > 0:
        raise ValueError(f"fps must be positive, got {fps!r}")
    if not -1.0 < lighting < 1.0:
        raise ValueError(f"lighting must lie in (-1, 1), got {lighting!r}")
    if not noise >= 0:
        raise ValueError(f"noise must be >= 0, got {noise!r}")
    defaults_fn, _ = KIND_MODELS[kind]
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), _MOTION]))
    opts = defaults_fn(rng, int(width), int(height))
    unknown = sorted(set(options) - set(opts))
    if unknown:
        raise ValueError(f"unknown option(s) {unknown} for {kind!r}; valid: {sorted(opts)}")
    opts.update(options)
    params = {"kind": kind, "width": int(width), "height": int(height), "frames": int(frames),
              "fps": float(fps), "seed": int(seed), "camera": camera, "lighting": float(lighting),
              "noise": float(noise)}
    params.update({k: _plain(v) for k, v in opts.items()})
    if post is not False and post is not None:
        params["post"] = _post.post_geometry(post, int(width), int(height), int(seed))
    return Scene(params)


class Scene:
    """A synthetic clip rendered on demand; build it with :func:`make_scene`.

    Attributes
    ----------
    kind, width, height, frames, fps, seed : as given to :func:`make_scene`.
    params : plain dict with everything needed to regenerate the scene.
    truth : :class:`Truth` (computed on first access).
    outlines : frame-0 outline polygon per feature, (N, 2) float32 image pixels, slightly larger
        than the feature, as a user would draw it (star-shaped about the centroid, N = 16-20).

    Besides :meth:`frame` and :meth:`mask`: :meth:`plate` (the frame without its features),
    :meth:`static_mask` (pixels showing only the static world) and :meth:`pose` (the analytic
    pose at real-valued times, e.g. at the sub-frame bounce instants).
    """

    def __init__(self, params: dict):
        self.params = params
        self.kind: str = params["kind"]
        self.width: int = params["width"]
        self.height: int = params["height"]
        self.frames: int = params["frames"]
        self.fps: float = params["fps"]
        self.seed: int = params["seed"]
        _, model = KIND_MODELS[self.kind]
        self._motion = model(params, self.frames, self.fps)
        self._specs = self._motion.features
        self._names = tuple(f.name for f in self._specs)
        ts = np.arange(self.frames, dtype=np.float64)
        self._cam = camera_path(params["camera"], ts, self.width, self.height, self.frames)
        self._cam_inv = np.linalg.inv(self._cam)
        self._zoom = np.sqrt(np.abs(np.linalg.det(self._cam[:, :2, :2])))
        self._poses = np.stack([self._motion.pose(i, ts) for i in range(len(self._specs))])
        self._gain = 1.0 - params["lighting"] * 0.5 * (1.0 - np.cos(np.pi * clip_phase(ts, self.frames)))
        # Draw far to near; features later in this order occlude earlier ones.
        self._order = sorted(range(len(self._specs)), key=lambda i: (-self._specs[i].depth, i))

    def __len__(self) -> int:
        return self.frames

    def __iter__(self):
        return (self.frame(t) for t in range(self.frames))

    def __repr__(self) -> str:
        return (f"Scene({self.kind!r}, {self.width}x{self.height}, frames={self.frames}, "
                f"camera={self.params['camera']!r}, seed={self.seed})")

    # ------------------------------------------------------------------ lazy resources
    @cached_property
    def _world(self) -> tuple[np.ndarray, np.ndarray]:
        w, h = self.width, self.height
        corners = np.array([[-0.5, -0.5, 1], [w - 0.5, -0.5, 1], [w - 0.5, h - 0.5, 1], [-0.5, h - 0.5, 1]])
        ref = np.einsum("tij,nj->tni", self._cam, corners)[..., :2].reshape(-1, 2)
        pad = 8
        origin = np.floor(ref.min(axis=0)) - pad
        size = (np.ceil(ref.max(axis=0)) + pad - origin).astype(int)
        canvas = render_world(
            self.seed, _WORLD, float(min(w, h)), (float(origin[0]), float(origin[1])),
            (int(size[0]), int(size[1])), base=hsv_rgb(40, 0.08, 0.55),
            floor_y=self.params["floor_y"] if self.kind == "bounce" else None,
            pivot=tuple(self.params["pivot"]) if self.kind == "pendulum" else None)
        return canvas, origin

    @cached_property
    def _textures(self) -> list[np.ndarray]:
        return [feature_texture(f.pattern, f.size, f.corner, f.hues,
                                np.random.SeedSequence([self.seed, _TEXTURE, i if f.look < 0 else f.look]))
                for i, f in enumerate(self._specs)]

    # ------------------------------------------------------------------ geometry
    def _check_t(self, t) -> int:
        if not isinstance(t, (int, np.integer)) or isinstance(t, bool):
            raise TypeError(f"frame index must be an integer, got {t!r}")
        if not 0 <= t < self.frames:
            raise IndexError(f"frame {t} out of range for a {self.frames}-frame scene")
        return int(t)

    def _local_affine(self, i: int, t: int) -> tuple[np.ndarray, float]:
        """3x3 map from frame-t image pixels to feature-local pixels, and image px per local px."""
        cx, cy, theta, s = self._poses[i, t]
        ang = self._specs[i].orient0 + theta
        ca, sa = np.cos(ang) / s, np.sin(ang) / s
        to_local = np.array([[ca, sa, -(ca * cx + sa * cy)], [-sa, ca, sa * cx - ca * cy], [0, 0, 1.0]])
        return to_local @ self._cam[t], s / self._zoom[t]

    def _box(self, i: int, t: int, clip: bool) -> tuple[int, int, int, int]:
        """Pixel bounds (x0, x1, y0, y1), half-open, of feature i in frame t."""
        f = self._specs[i]
        c = self._cam_inv[t] @ np.array([*self._poses[i, t, :2], 1.0])
        r = bounding_radius(f.shape, f.size, f.corner) * self._poses[i, t, 3] / self._zoom[t] + 2.0
        x0, x1 = int(np.floor(c[0] - r)), int(np.ceil(c[0] + r)) + 1
        y0, y1 = int(np.floor(c[1] - r)), int(np.ceil(c[1] + r)) + 1
        if clip:
            x0, x1 = max(x0, 0), min(x1, self.width)
            y0, y1 = max(y0, 0), min(y1, self.height)
        return x0, x1, y0, y1

    def _coverage(self, i: int, t: int, xs: np.ndarray, ys: np.ndarray):
        """Anti-aliased coverage of feature i at pixel centres ``xs`` x ``ys``, and local coords."""
        aff, px = self._local_affine(i, t)
        lx = aff[0, 0] * xs[None, :] + aff[0, 1] * ys[:, None] + aff[0, 2]
        ly = aff[1, 0] * xs[None, :] + aff[1, 1] * ys[:, None] + aff[1, 2]
        f = self._specs[i]
        alpha = np.clip(0.5 - px * shape_sdf(f.shape, f.size, f.corner, lx, ly), 0.0, 1.0)
        return alpha, lx, ly

    # ------------------------------------------------------------------ rendering
    def _plate_raw(self, t: int) -> np.ndarray:
        canvas, origin = self._world
        m = self._cam[t].copy()
        m[:2, 2] -= origin
        img = cv2.warpAffine(canvas, m[:2], (self.width, self.height),
                             flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_REPLICATE)
        if self.kind == "pendulum":
            p0, p1 = self._string(t)
            cv2.line(img, p0, p1, (30, 30, 32), self._string_width, cv2.LINE_AA, 4)
        return img

    @property
    def _string_width(self) -> int:
        return max(1, int(round(min(self.width, self.height) / 400)))

    def _string(self, t: int) -> tuple[tuple[int, int], tuple[int, int]]:
        ends = np.array([[*self.params["pivot"], 1.0], [*self._poses[0, t, :2], 1.0]]) @ self._cam_inv[t].T
        fixed = np.round(ends[:, :2] * 16).astype(np.int64)
        return (int(fixed[0, 0]), int(fixed[0, 1])), (int(fixed[1, 0]), int(fixed[1, 1]))

    def _finish(self, img: np.ndarray, t: int) -> np.ndarray:
        gain, sigma = float(self._gain[t]), self.params["noise"]
        if sigma == 0.0:
            return img if gain == 1.0 else cv2.convertScaleAbs(img, alpha=gain)
        rng = np.random.default_rng(np.random.SeedSequence([self.seed, _NOISE, t]))
        noise = _normal_table()[rng.integers(0, 1 << 16, img.shape, dtype=np.uint16)]
        out = cv2.addWeighted(img.astype(np.float32), gain, noise, sigma, 0.0)
        # Clip below first: convertScaleAbs rounds and saturates at 255 but takes |x|.
        return cv2.convertScaleAbs(cv2.max(out, 0.0))

    def frame(self, t: int) -> np.ndarray:
        """Frame ``t`` as an (H, W, 3) uint8 RGB image (deterministic)."""
        t = self._check_t(t)
        img = self._plate_raw(t)
        for i in self._order:
            x0, x1, y0, y1 = self._box(i, t, clip=True)
            if x0 >= x1 or y0 >= y1:
                continue
            xs, ys = np.arange(x0, x1, dtype=np.float64), np.arange(y0, y1, dtype=np.float64)
            alpha, lx, ly = self._coverage(i, t, xs, ys)
            tex = self._textures[i]
            c = (tex.shape[0] - 1) / 2.0
            colour = cv2.remap(tex, (lx * TEX_SCALE + c).astype(np.float32), (ly * TEX_SCALE + c).astype(np.float32),
                               cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
            roi = img[y0:y1, x0:x1].astype(np.float32)
            roi += alpha.astype(np.float32)[..., None] * (colour - roi)
            img[y0:y1, x0:x1] = np.clip(np.rint(roi), 0, 255).astype(np.uint8)
        _post.draw(img, self.params.get("post"), self._cam[t], self._zoom[t], self.seed)
        return self._finish(img, t)

    def plate(self, t: int) -> np.ndarray:
        """Frame ``t`` without the features (same lighting and noise): the clean background plate.

        The post (``post=True``) is part of the static world, so the plate shows it."""
        t = self._check_t(t)
        img = self._plate_raw(t)
        _post.draw(img, self.params.get("post"), self._cam[t], self._zoom[t], self.seed)
        return self._finish(img, t)

    def _post_cover(self, t: int, xs=None, ys=None) -> np.ndarray:
        xs = np.arange(self.width, dtype=np.float64) if xs is None else xs
        ys = np.arange(self.height, dtype=np.float64) if ys is None else ys
        return _post.coverage(self.params.get("post"), self._cam[t], self._zoom[t], xs, ys)

    def occluder_mask(self, t: int) -> np.ndarray:
        """(H, W) bool: where frame t shows the post (coverage >= 0.5); all False without one."""
        t = self._check_t(t)
        return self._post_cover(t) >= 0.5

    def mask(self, t: int) -> np.ndarray:
        """(H, W) uint8 labels of frame t: 0 background, k + 1 where ``features[k]`` is visible.

        A pixel belongs to a feature when its centre lies inside the feature's shape (coverage
        >= 0.5) and no nearer feature (nor the post) covers it.
        """
        t = self._check_t(t)
        labels = np.zeros((self.height, self.width), np.uint8)
        for i in self._order:
            x0, x1, y0, y1 = self._box(i, t, clip=True)
            if x0 >= x1 or y0 >= y1:
                continue
            alpha, _, _ = self._coverage(i, t, np.arange(x0, x1, dtype=np.float64), np.arange(y0, y1, dtype=np.float64))
            labels[y0:y1, x0:x1][alpha >= 0.5] = i + 1
        if "post" in self.params:
            labels[self._post_cover(t) >= 0.5] = 0
        return labels

    def static_mask(self, t: int) -> np.ndarray:
        """(H, W) bool: True where frame t shows only the static world (no feature, no string; the
        post is static world, and hides what passes behind it)."""
        t = self._check_t(t)
        moving = np.zeros((self.height, self.width), np.uint8)
        for i in self._order:
            x0, x1, y0, y1 = self._box(i, t, clip=True)
            if x0 >= x1 or y0 >= y1:
                continue
            alpha, _, _ = self._coverage(i, t, np.arange(x0, x1, dtype=np.float64), np.arange(y0, y1, dtype=np.float64))
            moving[y0:y1, x0:x1] |= (alpha > 0).astype(np.uint8)
        if "post" in self.params:
            moving[self._post_cover(t) >= 1.0] = 0     # the post hides what moves behind it
        if self.kind == "pendulum":
            p0, p1 = self._string(t)
            cv2.line(moving, p0, p1, 1, self._string_width + 2, cv2.LINE_8, 4)
        # One pixel more: the world blur and bilinear resampling spread edges by about a pixel.
        return cv2.dilate(moving, np.ones((3, 3), np.uint8)) == 0

    def pose(self, feature: str, t) -> np.ndarray:
        """Analytic pose ``(cx, cy, theta, s)`` of a feature at real-valued time(s) ``t`` in frames.

        Reference coordinates; ``theta`` and ``s`` relative to frame 0. Shape ``t.shape + (4,)``.
        Useful for sub-frame instants such as ``truth.bounces``.
        """
        i = self._names.index(feature)
        out = self._motion.pose(i, np.asarray(t, np.float64))
        p0 = self._poses[i, 0]
        out[..., 2] -= p0[2]
        out[..., 3] /= p0[3]
        return out

    # ------------------------------------------------------------------ truth
    def _visible(self, i: int, t: int) -> float:
        x0, x1, y0, y1 = self._box(i, t, clip=False)
        xs, ys = np.arange(x0, x1, dtype=np.float64), np.arange(y0, y1, dtype=np.float64)
        alpha, _, _ = self._coverage(i, t, xs, ys)
        total = alpha.sum()
        if total <= 0:
            return 0.0
        seen = alpha * ((xs >= 0) & (xs < self.width))[None, :] * ((ys >= 0) & (ys < self.height))[:, None]
        for j in self._order[self._order.index(i) + 1:]:
            seen = seen * (1.0 - self._coverage(j, t, xs, ys)[0])
        if "post" in self.params:
            seen = seen * (1.0 - self._post_cover(t, xs, ys))
        return float(np.clip(seen.sum() / total, 0.0, 1.0))

    @cached_property
    def truth(self) -> Truth:
        """Exact ground truth of the whole clip (computed once, read-only arrays)."""
        center, center_ref, angle, scale, visible, lcat = {}, {}, {}, {}, {}, {}
        for i, name in enumerate(self._names):
            pose = self._poses[i]
            ref = pose[:, :2].copy()
            img = np.einsum("tij,tj->ti", self._cam_inv, np.c_[ref, np.ones(self.frames)])[:, :2]
            th = pose[:, 2] - pose[0, 2]
            s = pose[:, 3] / pose[0, 3]
            rc = np.stack([np.cos(th) * ref[0, 0] - np.sin(th) * ref[0, 1],
                           np.sin(th) * ref[0, 0] + np.cos(th) * ref[0, 1]], axis=1)
            center[name], center_ref[name], angle[name], scale[name] = img, ref, th, s
            lcat[name] = np.c_[s, th, ref - s[:, None] * rc]
            visible[name] = np.array([self._visible(i, t) for t in range(self.frames)])
        return Truth(
            features=self._names, center=center, center_ref=center_ref, angle=angle, scale=scale,
            visible=visible, lcat=lcat, camera=self._cam.copy(),
            bounces={n: self._motion.bounces(i, self.frames) for i, n in enumerate(self._names)},
            depth={f.name: f.depth for f in self._specs},
            radius={f.name: float(f.size) for f in self._specs},
            gain=self._gain.copy(),
            post=tuple(self.params["post"]) if "post" in self.params else None)

    @cached_property
    def outlines(self) -> dict[str, np.ndarray]:
        """Frame-0 outline per feature: (N, 2) float32 image pixels, read-only."""
        out = {}
        for i, f in enumerate(self._specs):
            rng = np.random.default_rng(np.random.SeedSequence([self.seed, _OUTLINE, i]))
            # Frame 0 image pixels are reference pixels (H_0 = I).
            out[f.name] = drawn_outline(f, self._poses[i, 0], rng)
            out[f.name].flags.writeable = False
        return out

    @property
    def parents(self) -> dict[str, str]:
        """``{part: parent}`` of the features outlined as parts of another (:mod:`mcflow.vision.parts`)."""
        return dict(getattr(self._motion, "PARENTS", {}))
