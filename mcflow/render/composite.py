"""Premultiplied-alpha compositing of rendered layers onto frames (numpy, integer-exact).

All arithmetic is in uint16 on 8-bit values. ``div255(x)`` below is
``round(x / 255)`` exactly, for every x in 0..65025 (x / 255 is never a tie,
255 being odd, so the rounding direction is never in doubt). With
``A = layer alpha``, ``C = layer colour`` (premultiplied), ``F = frame``:

``over``:         ``out = min(255, C + div255(F * (255 - A)))``
``over_layers``:  the same, on all four channels of two premultiplied layers.

With ``opacity < 1`` it is quantised to ``w = floor(opacity * 255 + 0.5)`` and the
result is rounded once, in uint32:
``out = min(255, round((C * w * 255 + F * (255**2 - A * w)) / 255**2))``
(for ``w = 255`` this is the formula above). That is within 0.5 level of the
real-valued ``C * w/255 + F * (1 - A * w / 255**2)`` and within 1 level of
the same with ``opacity`` itself. The ``min`` only bites on invalid
premultiplied input (colour above alpha).
"""

from __future__ import annotations

import numpy as np


def _div255(x: np.ndarray) -> np.ndarray:
    """``round(x / 255)`` for uint16 ``x`` in 0..65025, in place."""
    x += 128
    x += x >> 8
    x >>= 8
    return x


def _check_layer(layer: np.ndarray, name: str) -> None:
    if layer.dtype != np.uint8 or layer.ndim != 3 or layer.shape[2] != 4:
        raise ValueError(f"{name} must be an (H, W, 4) uint8 premultiplied RGBA array, got {layer.dtype} {layer.shape}")


def _weight(opacity: float) -> int:
    if not 0.0 <= float(opacity) <= 1.0:
        raise ValueError(f"opacity must be in [0, 1], got {opacity}")
    return int(np.floor(float(opacity) * 255 + 0.5))


def _over(top: np.ndarray, bottom: np.ndarray, w: int) -> np.ndarray:
    """``top`` (premultiplied, 4 channels) over the first channels of ``bottom``, weight ``w``/255."""
    n = bottom.shape[2]
    if w == 255:
        out = bottom.astype(np.uint16)
        out *= 255 - top[..., 3:4].astype(np.uint16)
        _div255(out)
        out += top[..., :n]
    else:
        # One rounding for the whole expression: x / 255**2 is never a tie (255**2 is odd).
        t = top.astype(np.uint32)
        out = bottom.astype(np.uint32)
        out *= 65025 - t[..., 3:4] * w
        out += t[..., :n] * (w * 255)
        out += 32512
        out //= 65025
    np.minimum(out, 255, out=out)
    return out.astype(np.uint8)


def _over_box(top: np.ndarray, bottom: np.ndarray, w: int) -> np.ndarray:
    """:func:`_over`, computed only inside the bounding box of ``top``'s non-zero pixels (a cue layer
    is mostly empty); outside it a zero ``top`` leaves ``bottom`` exactly as it is."""
    if top.flags.c_contiguous:   # RGBA pixels as 32-bit words: a 4x shorter (and vectorised) scan
        words = top.view(np.uint32).reshape(top.shape[:2])
        rows = np.flatnonzero(words.max(axis=1))
        cols = np.flatnonzero(words[rows[0]: rows[-1] + 1].max(axis=0)) if len(rows) else rows
    else:
        rows = np.flatnonzero(top.reshape(top.shape[0], -1).any(axis=1))
        cols = np.flatnonzero(top[rows[0]: rows[-1] + 1].any(axis=(0, 2))) if len(rows) else rows
    if len(rows) == 0:
        return bottom.copy()
    box = np.s_[rows[0]: rows[-1] + 1, cols[0]: cols[-1] + 1]
    out = bottom.copy()
    out[box] = _over(top[box], bottom[box], w)
    return out


def over(layer: np.ndarray, frame: np.ndarray, opacity: float = 1.0) -> np.ndarray:
    """Composite a premultiplied RGBA layer over an opaque RGB frame.

    Parameters
    ----------
    layer : (H, W, 4) uint8
        Premultiplied RGBA, row 0 = top (as `DiscRenderer.render` returns).
    frame : (H, W, 3) uint8
        Opaque RGB image of the same size.
    opacity : float
        Extra layer opacity in [0, 1], quantised to 1/255.

    Returns
    -------
    (H, W, 3) uint8
        New array ``min(255, C + div255(F * (255 - A)))`` at full opacity
        (see the module docstring for the exact rounding); ``frame`` is not
        modified.
    """
    _check_layer(layer, "layer")
    if frame.dtype != np.uint8 or frame.ndim != 3 or frame.shape[2] != 3:
        raise ValueError(f"frame must be an (H, W, 3) uint8 RGB array, got {frame.dtype} {frame.shape}")
    if frame.shape[:2] != layer.shape[:2]:
        raise ValueError(f"layer is {layer.shape[1]}x{layer.shape[0]} but frame is {frame.shape[1]}x{frame.shape[0]}")
    w = _weight(opacity)
    if w == 0:
        return frame.copy()
    return _over_box(layer, frame, w)


def over_layers(bottom: np.ndarray, top: np.ndarray, opacity: float = 1.0) -> np.ndarray:
    """Composite premultiplied RGBA ``top`` over premultiplied RGBA ``bottom``.

    Parameters
    ----------
    bottom, top : (H, W, 4) uint8
        Premultiplied RGBA layers of the same size, row 0 = top.
    opacity : float
        Extra opacity of ``top`` in [0, 1], quantised to 1/255.

    Returns
    -------
    (H, W, 4) uint8
        Premultiplied RGBA ``min(255, T + div255(B * (255 - T_alpha)))`` at
        full opacity (rounding as in `over`), channel-wise including alpha. Associative up to rounding, so a stack of
        layers can be flattened bottom-up or top-down.
    """
    _check_layer(bottom, "bottom")
    _check_layer(top, "top")
    if bottom.shape != top.shape:
        raise ValueError(f"layer shapes differ: bottom {bottom.shape}, top {top.shape}")
    w = _weight(opacity)
    if w == 0:
        return bottom.copy()
    return _over_box(top, bottom, w)


def premultiply(rgba: np.ndarray) -> np.ndarray:
    """Convert straight-alpha RGBA to premultiplied: ``rgb <- div255(rgb * a)``, alpha kept.

    Parameters
    ----------
    rgba : (H, W, 4) uint8
        Straight (non-premultiplied) RGBA.

    Returns
    -------
    (H, W, 4) uint8
        Premultiplied RGBA.
    """
    import cv2

    _check_layer(rgba, "rgba")
    out = np.array(rgba, np.uint8, copy=True)
    a = np.ascontiguousarray(rgba[..., 3])
    # round(rgb * a / 255): never a tie (255 is odd), so the float product rounds as div255 would
    out[..., :3] = cv2.multiply(np.ascontiguousarray(rgba[..., :3]), cv2.merge([a, a, a]), scale=1.0 / 255)
    return out
