"""Synthetic scenes that a tracker finds hard (issue 13): look-alikes that cross, an object that
grows threefold while it turns, an object that leaves the frame and comes back, and a subject in
two parts (a hand swinging on a turning body).

Same conventions as :mod:`.motion`: poses ``(cx, cy, theta, s)`` in reference pixels, functions of
the clip phase ``tau = t / (frames - 1)`` so any clip length plays the whole motion.
"""

from __future__ import annotations

import numpy as np

from . import motion
from .motion import FeatureSpec, arched_path, clip_phase


# ------------------------------------------------------------------------------- twins

def twins_defaults(rng: np.random.Generator, width: int, height: int) -> dict:
    """Seeded default options of a twins scene: two identical balls that cross at mid-clip (one in
    front of the other), a box and a third ball crossing their paths at other times."""
    unit = min(width, height)
    jit = rng.uniform(-0.02, 0.02, size=4)
    return {
        "radius": max(4.0, 0.07 * unit),
        "box_half": max(4.0, 0.065 * unit),
        "twin_a_path": [[0.15 * width, (0.45 + jit[0]) * height], [0.85 * width, (0.55 + jit[1]) * height]],
        "twin_b_path": [[0.85 * width, (0.42 + jit[2]) * height], [0.15 * width, (0.58 + jit[3]) * height]],
        "box_path": [[0.3 * width, 0.82 * height], [0.7 * width, 0.18 * height]],
        "ball_path": [[0.6 * width, 0.85 * height], [0.2 * width, 0.2 * height]],
        "twin_a_arc": 0.02 * height, "twin_b_arc": -0.02 * height, "box_arc": 0.08 * width,
        "ball_arc": -0.06 * width,
        "twin_a_spin": 1.4, "twin_b_spin": -1.1, "box_spin": 0.9, "ball_spin": -0.8,
        "hues": [[rng.uniform(105, 135), rng.uniform(50, 60), rng.uniform(330, 350)],
                 [rng.uniform(200, 220), rng.uniform(25, 40), rng.uniform(160, 175)],
                 [rng.uniform(0, 20), rng.uniform(45, 60), rng.uniform(215, 240)]],
    }


class TwinsMotion:
    """``twin_a`` (depth 0) and ``twin_b`` (depth 1): the same ball, texture and all, on paths that
    cross at mid-clip; ``box`` (depth 2) and ``ball`` (depth 3) cross the scene on diagonals."""

    NAMES = ("twin_a", "twin_b", "box", "ball")

    def __init__(self, opts: dict, frames: int, fps: float):
        self.o, self.frames = opts, frames
        twin, box, ball = (tuple(float(v) for v in h) for h in opts["hues"])
        r, half = float(opts["radius"]), float(opts["box_half"])
        self.features = (
            FeatureSpec("twin_a", "disc", r, 0.0, 0.0, 0, "ball", twin),
            FeatureSpec("twin_b", "disc", r, 0.0, 0.0, 1, "ball", twin, look=0),
            FeatureSpec("box", "box", half, 0.25 * half, 0.3, 2, "box", box),
            FeatureSpec("ball", "disc", 0.8 * r, 0.0, 0.0, 3, "ball", ball),
        )

    def bounces(self, index: int, frames: int) -> tuple[float, ...]:
        return ()

    def pose(self, index: int, t: np.ndarray) -> np.ndarray:
        return arched_path(self.o, self.NAMES[index], clip_phase(t, self.frames))


# -------------------------------------------------------------------------------- grow

def grow_defaults(rng: np.random.Generator, width: int, height: int) -> dict:
    """Seeded default options of a grow scene: a box coming towards the camera (three times its
    first size at the end) while it turns, and a ball passing behind it."""
    unit = min(width, height)
    return {
        "box_half": max(4.0, 0.055 * unit),
        "growth": 3.0,
        "box_path": [[rng.uniform(0.22, 0.28) * width, 0.35 * height], [0.55 * width, 0.5 * height]],
        "box_arc": 0.05 * height,
        "box_spin": rng.uniform(1.1, 1.4),
        "ball_radius": max(4.0, 0.05 * unit),
        "ball_path": [[0.9 * width, 0.45 * height], [0.1 * width, 0.4 * height]],
        "ball_arc": 0.04 * height,
        "ball_spin": -1.5,
        "hues": [[rng.uniform(200, 220), rng.uniform(25, 40), rng.uniform(160, 175)],
                 [rng.uniform(0, 20), rng.uniform(45, 60), rng.uniform(215, 240)]],
    }


class GrowMotion:
    """``box`` (depth 0) grows from 1 to ``growth`` times its size (geometrically: a steady approach)
    as it turns by ``box_spin``; ``ball`` (depth 1) crosses below and behind it."""

    NAMES = ("box", "ball")

    def __init__(self, opts: dict, frames: int, fps: float):
        self.o, self.frames = opts, frames
        if not opts["growth"] > 0:
            raise ValueError(f"growth must be > 0, got {opts['growth']!r}")
        box, ball = (tuple(float(v) for v in h) for h in opts["hues"])
        half = float(opts["box_half"])
        self.features = (FeatureSpec("box", "box", half, 0.25 * half, 0.2, 0, "box", box),
                         FeatureSpec("ball", "disc", float(opts["ball_radius"]), 0.0, 0.0, 1, "ball", ball))

    def bounces(self, index: int, frames: int) -> tuple[float, ...]:
        return ()

    def pose(self, index: int, t: np.ndarray) -> np.ndarray:
        tau = clip_phase(t, self.frames)
        out = arched_path(self.o, self.NAMES[index], tau)
        if index == 0:
            out[..., 3] = float(self.o["growth"]) ** tau
        return out


# -------------------------------------------------------------------------------- exit

def exit_defaults(rng: np.random.Generator, width: int, height: int) -> dict:
    """Seeded default options of an exit scene: a ball that runs out of the right edge of the frame
    and comes back, and a box drifting across the view the whole time."""
    unit = min(width, height)
    return {
        "radius": max(4.0, 0.06 * unit),
        "x0": rng.uniform(0.22, 0.3) * width,
        "reach": 1.0 * width,
        "y": [rng.uniform(0.35, 0.45) * height, rng.uniform(0.55, 0.65) * height],
        "spin": 2.0,
        "box_half": max(4.0, 0.06 * unit),
        "box_path": [[0.2 * width, 0.8 * height], [0.5 * width, 0.75 * height]],
        "box_arc": 0.03 * height,
        "box_spin": 0.6,
        "hues": [[rng.uniform(0, 20), rng.uniform(45, 60), rng.uniform(215, 240)],
                 [rng.uniform(200, 220), rng.uniform(25, 40), rng.uniform(160, 175)]],
    }


class ExitMotion:
    """``ball`` (depth 0): ``x = x0 + reach sin(pi tau)``, out of the frame's right edge round
    mid-clip and back to where it started; ``y`` goes linearly between the two values. ``box``
    (depth 1) drifts along the bottom, always in view."""

    NAMES = ("ball", "box")

    def __init__(self, opts: dict, frames: int, fps: float):
        self.o, self.frames = opts, frames
        ball, box = (tuple(float(v) for v in h) for h in opts["hues"])
        half = float(opts["box_half"])
        self.features = (FeatureSpec("ball", "disc", float(opts["radius"]), 0.0, 0.0, 0, "ball", ball),
                         FeatureSpec("box", "box", half, 0.25 * half, 0.1, 1, "box", box))

    def bounces(self, index: int, frames: int) -> tuple[float, ...]:
        return ()

    def pose(self, index: int, t: np.ndarray) -> np.ndarray:
        tau = clip_phase(t, self.frames)
        if index == 1:
            return arched_path(self.o, "box", tau)
        (y0, y1) = self.o["y"]
        out = np.empty(tau.shape + (4,))
        out[..., 0] = self.o["x0"] + self.o["reach"] * np.sin(np.pi * tau)
        out[..., 1] = y0 + (y1 - y0) * tau
        out[..., 2] = self.o["spin"] * tau
        out[..., 3] = 1.0
        return out


# ------------------------------------------------------------------------------- parts

def parts_defaults(rng: np.random.Generator, width: int, height: int) -> dict:
    """Seeded default options of a parts scene: a box (the body) crossing the view while it turns,
    and a ball (the hand) held at its edge, swinging to and fro about the body's centre."""
    unit = min(width, height)
    half, radius = max(4.0, 0.09 * unit), max(4.0, 0.045 * unit)
    return {
        "body_half": half,
        "hand_radius": radius,
        "reach": half + 0.6 * radius,
        "body_path": [[0.2 * width, rng.uniform(0.45, 0.55) * height], [0.8 * width, rng.uniform(0.45, 0.55) * height]],
        "body_arc": 0.1 * height,
        "body_spin": rng.uniform(1.4, 1.8),
        "hand_angle": rng.uniform(-0.3, 0.3),
        "swing": 0.5,
        "swings": 1.5,
        "hues": [[rng.uniform(200, 220), rng.uniform(25, 40), rng.uniform(160, 175)],
                 [rng.uniform(0, 20), rng.uniform(45, 60), rng.uniform(215, 240)]],
    }


class PartsMotion:
    """``hand`` (depth 0, a part of ``body``) at ``reach`` from the centre of ``body`` (depth 1), at
    the angle ``hand_angle + body's turn + swing sin(2 pi swings tau)``; it turns with that angle."""

    NAMES = ("body", "hand")
    PARENTS = {"hand": "body"}

    def __init__(self, opts: dict, frames: int, fps: float):
        self.o, self.frames = opts, frames
        body, hand = (tuple(float(v) for v in h) for h in opts["hues"])
        half = float(opts["body_half"])
        self.features = (FeatureSpec("body", "box", half, 0.25 * half, 0.0, 1, "box", body),
                         FeatureSpec("hand", "disc", float(opts["hand_radius"]), 0.0, 0.0, 0, "ball", hand))

    def bounces(self, index: int, frames: int) -> tuple[float, ...]:
        return ()

    def pose(self, index: int, t: np.ndarray) -> np.ndarray:
        tau = clip_phase(t, self.frames)
        body = arched_path(self.o, "body", tau)
        if index == 0:
            return body
        a = self.o["hand_angle"] + body[..., 2] + self.o["swing"] * np.sin(2 * np.pi * self.o["swings"] * tau)
        out = body.copy()
        out[..., 0] += self.o["reach"] * np.cos(a)
        out[..., 1] += self.o["reach"] * np.sin(a)
        out[..., 2] = a
        return out


HARD_MODELS = {
    "twins": (twins_defaults, TwinsMotion),
    "grow": (grow_defaults, GrowMotion),
    "exit": (exit_defaults, ExitMotion),
    "parts": (parts_defaults, PartsMotion),
}

# every scene kind: those of :mod:`.motion`, then these
KIND_MODELS = {**motion.KIND_MODELS, **HARD_MODELS}
