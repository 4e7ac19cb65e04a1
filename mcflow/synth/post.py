"""The static occluder of a synthetic scene (``post=True``): a vertical concrete post of the world,
drawn in front of every feature, with an exact anti-aliased coverage."""

from __future__ import annotations

import numpy as np

_POST = 6    # its random stream, SeedSequence([seed, _POST]) (the scene's streams are 1..5)


def post_geometry(post, width: int, height: int, seed: int) -> list[float]:
    """``[x, half_width]`` of the post in reference pixels: seeded for ``True``, else as given."""
    if post is True:
        rng = np.random.default_rng(np.random.SeedSequence([seed, _POST]))
        return [float(rng.uniform(0.40, 0.50) * width), float(max(3.0, 0.02 * min(width, height)))]
    try:
        x, hw = (float(v) for v in post)
    except (TypeError, ValueError):
        raise ValueError(f"post must be True or [x, half_width], got {post!r}") from None
    if not (np.isfinite(x) and np.isfinite(hw) and hw > 0):
        raise ValueError(f"post [x, half_width] must be finite with half_width > 0, got {post!r}")
    return [x, hw]


def _reference(cam: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Reference coordinates (rx, ry) of the pixel centres ``xs`` x ``ys`` (image -> reference ``cam``)."""
    den = cam[2, 0] * xs[None, :] + cam[2, 1] * ys[:, None] + cam[2, 2]
    rx = (cam[0, 0] * xs[None, :] + cam[0, 1] * ys[:, None] + cam[0, 2]) / den
    ry = (cam[1, 0] * xs[None, :] + cam[1, 1] * ys[:, None] + cam[1, 2]) / den
    return rx, ry


def coverage(post, cam: np.ndarray, zoom: float, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Anti-aliased coverage (len(ys), len(xs)) float32 of the post ``[x, half_width]`` (None: zeros)
    at pixel centres ``xs`` x ``ys`` of a frame whose camera is ``cam`` (zoom: reference px per image px)."""
    if post is None:
        return np.zeros((len(ys), len(xs)), np.float32)
    x_post, half = post
    rx, _ = _reference(cam, xs, ys)
    sdf = np.abs(rx - x_post) - half                # reference pixels
    return np.clip(0.5 - sdf / zoom, 0.0, 1.0).astype(np.float32)


def draw(img: np.ndarray, post, cam: np.ndarray, zoom: float, seed: int) -> None:
    """Composite the post (None: nothing) into ``img`` (H, W, 3) uint8, in place: light concrete, a
    little darker to one side, with a fine seeded grain that moves with the world."""
    if post is None:
        return
    h, w = img.shape[:2]
    xs, ys = np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64)
    alpha = coverage(post, cam, zoom, xs, ys)
    if not alpha.any():
        return
    x_post, half = post
    rx, ry = _reference(cam, xs, ys)
    u = (rx - x_post) / half
    grain = np.sin(0.9 * ry + 3.1 * np.sin(0.23 * ry + seed)) * np.cos(1.7 * rx + 0.5 * ry)
    shade = 196.0 - 14.0 * u + 6.0 * grain
    colour = np.stack([shade, shade - 3.0, shade - 10.0], axis=-1).astype(np.float32)
    a = alpha[..., None]
    img[:] = np.clip(np.rint(img.astype(np.float32) * (1.0 - a) + colour * a), 0, 255).astype(np.uint8)
