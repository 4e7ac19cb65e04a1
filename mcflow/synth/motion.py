"""Analytic motion for synthetic scenes: camera paths and feature trajectories.

All feature poses live in the reference (frame-0, camera-compensated) coordinates, which are
also the world's coordinates. A pose is ``(cx, cy, theta, s)``: centroid in pixels, rotation in
radians relative to frame 0 and uniform scale relative to frame 0, so that the LCAT of the
paper's Eq. (1) maps a frame-0 point ``x`` to ``c_t + s R(theta) (x - c_0)``.

Time is in frames (float, so that sub-frame instants such as bounces can be evaluated);
physical constants (gravity, pendulum period) are in seconds and converted with ``fps``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FeatureSpec:
    """Static description of one feature (sizes in reference pixels at frame 0)."""

    name: str
    shape: str          # "disc" or "box"
    size: float         # disc radius, or half side of the box
    corner: float       # corner radius of the box (0 for a disc)
    orient0: float      # orientation of the shape's axes at frame 0, radians
    depth: int          # 0 = nearest
    pattern: str        # texture pattern, see textures.feature_texture
    hues: tuple[float, float, float]
    look: int = -1      # index of the feature whose texture this one shares (a twin); -1: its own


def clip_phase(t: np.ndarray, frames: int) -> np.ndarray:
    """Normalised clip time ``tau = t / (frames - 1)`` (0 for a one-frame clip)."""
    return np.asarray(t, np.float64) / max(frames - 1, 1)


def camera_path(mode: str, t: np.ndarray, width: int, height: int, frames: int) -> np.ndarray:
    """Homographies mapping frame-t image pixels to reference (frame 0) pixels.

    The camera is a similarity about the view centre: ``q = c + d(t) + z(t) R(rho(t)) (p - c)``
    with pan ``d``, zoom ``z`` (reference pixels per image pixel; < 1 zooms in) and roll ``rho``.
    Being affine, it maps centroids to centroids exactly, so the truth ``center`` and
    ``center_ref`` are consistent without approximation. The path spans the clip (a function
    of ``tau = t / (frames - 1)``), so any clip length gets one smooth sweep.

    Parameters
    ----------
    mode : ``"static"``, ``"pan"`` (to the left by up to 0.15 W and back, with a gentle
        vertical dip) or ``"panzoom"`` (the pan plus a slow zoom-in to 0.88 and a small roll).
    t : (T,) frame times.
    frames : clip length.

    Returns
    -------
    (T, 3, 3) float64, identity at t = 0.
    """
    # The pan goes left: the bounce starts on the left, and must not leave a short clip's view.
    phase = np.pi * clip_phase(t, frames)
    n = phase.shape[0]
    hom = np.zeros((n, 3, 3))
    hom[:, 0, 0] = hom[:, 1, 1] = hom[:, 2, 2] = 1.0
    if mode == "static":
        return hom
    if mode not in ("pan", "panzoom"):
        raise ValueError(f"unknown camera {mode!r}; expected 'static', 'pan' or 'panzoom'")
    dx = -0.15 * width * np.sin(phase)
    dy = 0.04 * height * 0.5 * (1.0 - np.cos(2.0 * phase))
    zoom = np.ones(n)
    roll = np.zeros(n)
    if mode == "panzoom":
        zoom = 1.0 - 0.12 * 0.5 * (1.0 - np.cos(phase))
        roll = 0.035 * np.sin(phase)
    cx, cy = (width - 1) / 2.0, (height - 1) / 2.0
    a, b = zoom * np.cos(roll), zoom * np.sin(roll)
    hom[:, 0, 0], hom[:, 0, 1] = a, -b
    hom[:, 1, 0], hom[:, 1, 1] = b, a
    hom[:, 0, 2] = cx + dx - (a * cx - b * cy)
    hom[:, 1, 2] = cy + dy - (b * cx + a * cy)
    return hom


# ----------------------------------------------------------------------------- bounce

def bounce_defaults(rng: np.random.Generator, width: int, height: int) -> dict:
    """Seeded default options of a bouncing-ball scene (reference pixels, seconds)."""
    unit = min(width, height)
    radius = max(4.0, 0.055 * unit)
    floor_y = 0.86 * height
    y0 = rng.uniform(0.14, 0.24) * height
    drop_time = rng.uniform(0.45, 0.55)
    vx = rng.uniform(0.14, 0.19) * width
    return {
        "radius": radius,
        "floor_y": floor_y,
        "start": [rng.uniform(0.15, 0.22) * width, y0],
        "vx": vx,
        "vy": 0.0,
        "gravity": 2.0 * (floor_y - radius - y0) / drop_time**2,
        "restitution": 0.8,
        "spin": vx / radius,
        "hues": [rng.uniform(0, 20), rng.uniform(45, 60), rng.uniform(215, 240)],
    }


class BounceMotion:
    """A rigid ball under gravity bouncing on a horizontal floor with restitution ``e``.

    Each flight is an exact parabola; impacts are where the centre reaches ``floor_y - radius``,
    solved in closed form, so the ball never penetrates the floor. When a rebound would rise
    less than half a pixel the ball settles on the floor and keeps rolling (this avoids the Zeno
    cascade of ever shorter hops); that settling contact is the last reported bounce, the only
    one after which the vertical velocity is zero rather than reversed. The ball spins at a
    constant rate (``spin``, default ``vx / radius``: rolling without slipping).
    """

    def __init__(self, opts: dict, frames: int, fps: float):
        self.o = opts
        self.fps = fps
        g, e = float(opts["gravity"]), float(opts["restitution"])
        if g <= 0 or not 0.0 <= e < 1.0:
            raise ValueError("bounce needs gravity > 0 and 0 <= restitution < 1")
        y_rest = opts["floor_y"] - opts["radius"]
        y0, vy0 = float(opts["start"][1]), float(opts["vy"])
        if y0 > y_rest:
            raise ValueError("bounce: the ball starts below the floor")
        duration = max(frames - 1, 0) / fps
        # Flights as (start time s, start y, start vy); vy positive downwards.
        t_hit = (-vy0 + np.sqrt(vy0**2 + 2 * g * (y_rest - y0))) / g
        self.flights = [(0.0, y0, vy0)]
        self.impacts: list[float] = []
        v_in = vy0 + g * t_hit
        t_now = t_hit
        self.rest_time = np.inf
        # Flights are generated a second past the clip so that sub-frame queries near the end work.
        while t_now <= duration + 1.0:
            self.impacts.append(t_now)
            v_out = e * v_in
            if v_out**2 / (2 * g) < 0.5:
                self.rest_time = t_now
                break
            self.flights.append((t_now, y_rest, -v_out))
            t_now += 2 * v_out / g
            v_in = v_out
        self.y_rest = y_rest
        self.features = (FeatureSpec("ball", "disc", float(opts["radius"]), 0.0, 0.0, 0, "ball",
                                     tuple(float(h) for h in opts["hues"])),)

    def bounces(self, index: int, frames: int) -> tuple[float, ...]:
        return tuple(float(t * self.fps) for t in self.impacts if t * self.fps <= frames - 1)

    def pose(self, index: int, t: np.ndarray) -> np.ndarray:
        ts = np.asarray(t, np.float64) / self.fps
        g = float(self.o["gravity"])
        starts = np.array([f[0] for f in self.flights])
        k = np.clip(np.searchsorted(starts, ts, side="right") - 1, 0, len(starts) - 1)
        t0 = starts[k]
        y0 = np.array([f[1] for f in self.flights])[k]
        v0 = np.array([f[2] for f in self.flights])[k]
        dt = ts - t0
        y = np.minimum(y0 + v0 * dt + 0.5 * g * dt * dt, self.y_rest)
        y = np.where(ts >= self.rest_time, self.y_rest, y)
        x = self.o["start"][0] + self.o["vx"] * ts
        out = np.empty(ts.shape + (4,))
        out[..., 0], out[..., 1] = x, y
        out[..., 2] = self.o["spin"] * ts
        out[..., 3] = 1.0
        return out


# ----------------------------------------------------------------------------- pendulum

def pendulum_defaults(rng: np.random.Generator, width: int, height: int) -> dict:
    """Seeded default options of a pendulum scene (reference pixels, seconds, radians)."""
    unit = min(width, height)
    radius = max(4.0, 0.065 * unit)
    pivot = [width * rng.uniform(0.47, 0.53), 0.07 * height]
    length = 0.6 * height
    # Keep the swing inside the view for wide and tall frames alike.
    amp = min(rng.uniform(0.4, 0.5), float(np.arcsin(min(1.0, (0.22 * width) / length))))
    return {
        "radius": radius,
        "pivot": pivot,
        "length": length,
        "amplitude": amp,
        "period": rng.uniform(1.3, 1.6),
        "hues": [rng.uniform(285, 310), rng.uniform(170, 190), rng.uniform(50, 60)],
    }


class PendulumMotion:
    """A bob on a string: ``phi(t) = A sin(2 pi t / period)``, centre on the circular arc.

    The bob hangs rigidly from the string, so it turns with it: ``theta = -phi``. The motion is
    smooth (only a G1 turn at each end of the swing), so no collisions are reported.
    """

    def __init__(self, opts: dict, frames: int, fps: float):
        self.o = opts
        self.fps = fps
        if opts["period"] <= 0 or opts["length"] <= 0:
            raise ValueError("pendulum needs period > 0 and length > 0")
        self.features = (FeatureSpec("bob", "disc", float(opts["radius"]), 0.0, 0.0, 0, "ball",
                                     tuple(float(h) for h in opts["hues"])),)

    def phi(self, t: np.ndarray) -> np.ndarray:
        ts = np.asarray(t, np.float64) / self.fps
        return self.o["amplitude"] * np.sin(2.0 * np.pi * ts / self.o["period"])

    def bounces(self, index: int, frames: int) -> tuple[float, ...]:
        return ()

    def pose(self, index: int, t: np.ndarray) -> np.ndarray:
        phi = self.phi(t)
        px, py = self.o["pivot"]
        out = np.empty(phi.shape + (4,))
        out[..., 0] = px + self.o["length"] * np.sin(phi)
        out[..., 1] = py + self.o["length"] * np.cos(phi)
        out[..., 2] = -(phi - self.phi(np.zeros(())))
        out[..., 3] = 1.0
        return out


# ----------------------------------------------------------------------------- crossing

def arched_path(opts: dict, name: str, tau: np.ndarray) -> np.ndarray:
    """Poses on a straight path from ``NAME_path[0]`` to ``NAME_path[1]``, arched by ``NAME_arc``
    px at mid-clip, turning by ``NAME_spin`` radians over the clip; scale 1."""
    (x0, y0), (x1, y1) = opts[f"{name}_path"]
    out = np.empty(tau.shape + (4,))
    out[..., 0] = x0 + (x1 - x0) * tau
    out[..., 1] = y0 + (y1 - y0) * tau - opts[f"{name}_arc"] * np.sin(np.pi * tau)
    out[..., 2] = opts[f"{name}_spin"] * tau
    out[..., 3] = 1.0
    return out


def crossing_defaults(rng: np.random.Generator, width: int, height: int) -> dict:
    """Seeded default options of a crossing scene; paths cross at mid-clip."""
    unit = min(width, height)
    jit = rng.uniform(-0.02, 0.02, size=4)
    return {
        "ball_radius": max(4.0, 0.075 * unit),
        "box_half": max(4.0, 0.08 * unit),
        "ball_path": [[0.2 * width, (0.6 + jit[0]) * height], [0.8 * width, (0.5 + jit[1]) * height]],
        "box_path": [[0.8 * width, (0.4 + jit[2]) * height], [0.2 * width, (0.52 + jit[3]) * height]],
        "ball_arc": 0.07 * height,
        "box_arc": -0.04 * height,
        "ball_spin": 1.6,
        "box_spin": -1.2,
        "box_orient": 0.2,
        "ball_scale": 0.92,
        "box_scale": 1.15,
        "hues": [[rng.uniform(105, 135), rng.uniform(50, 60), rng.uniform(330, 350)],
                 [rng.uniform(200, 220), rng.uniform(25, 40), rng.uniform(160, 175)]],
    }


class CrossingMotion:
    """A ball (behind, depth 1) and a box (in front, depth 0) on gently arched straight paths.

    Positions, spins and scales are functions of the clip phase ``tau``, so the two cross at
    mid-clip whatever the clip length; the box grows and the ball shrinks as if they moved
    towards and away from the camera.
    """

    def __init__(self, opts: dict, frames: int, fps: float):
        self.o = opts
        self.frames = frames
        hb, hx = (tuple(float(v) for v in h) for h in opts["hues"])
        half = float(opts["box_half"])
        self.features = (
            FeatureSpec("ball", "disc", float(opts["ball_radius"]), 0.0, 0.0, 1, "ball", hb),
            FeatureSpec("box", "box", half, 0.25 * half, float(opts["box_orient"]), 0, "box", hx),
        )

    def bounces(self, index: int, frames: int) -> tuple[float, ...]:
        return ()

    def pose(self, index: int, t: np.ndarray) -> np.ndarray:
        name = "ball" if index == 0 else "box"
        tau = clip_phase(t, self.frames)
        out = arched_path(self.o, name, tau)
        out[..., 3] = 1.0 + (self.o[f"{name}_scale"] - 1.0) * tau
        return out


KIND_MODELS = {
    "bounce": (bounce_defaults, BounceMotion),
    "pendulum": (pendulum_defaults, PendulumMotion),
    "crossing": (crossing_defaults, CrossingMotion),
}
