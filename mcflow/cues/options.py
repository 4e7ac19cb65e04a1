"""The style sections as typed options: what the pure cue functions take instead of raw dicts.

Each is built once per frame from a style section already validated against (and filled from)
``styles/default.yaml``'s schema, so no default is repeated here; a field's name says its unit
where it has one (``width_px`` is a diameter everywhere).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass


def _rgb(value) -> tuple[float, float, float]:
    r, g, b = (float(c) for c in list(value)[:3])
    return r, g, b


@dataclass(frozen=True)
class StreakStyle:
    """``streak``: discs swept along a chosen section (paper Sec. 4.1)."""

    width_px: float      # diameter of the disc at the streak's head
    duration: float      # frames: how far back in time the streak reaches (the paper's Delta)
    color: tuple[float, float, float]
    opacity: float       # at the head
    size_decay: float    # fraction the diameter shrinks by over `duration` frames of age
    alpha_decay: float   # fraction the opacity fades by over `duration` frames of age
    spacing_px: float    # between successive disc centres
    secondary: int       # sketchy copies beside each streak
    jitter_px: float     # offset amplitude of the copies
    fade_in: float       # frames: a new streak's opacity rises from 0 over this many
    fade_out: float      # frames: an ended streak fades and shortens to nothing over this many

    @classmethod
    def from_section(cls, s: Mapping) -> StreakStyle:
        return cls(width_px=float(s["width"]), duration=float(s["duration"]), color=_rgb(s["color"]),
                   opacity=float(s["opacity"]), size_decay=float(s["size_decay"]),
                   alpha_decay=float(s["alpha_decay"]), spacing_px=float(s["spacing"]),
                   secondary=int(s["secondary"]), jitter_px=float(s["jitter"]),
                   fade_in=float(s["fade_in"]), fade_out=float(s["fade_out"]))


@dataclass(frozen=True)
class GhostStyle:
    """``ghost``: copies of the trailing edge along the streak."""

    enabled: bool
    interval: float      # frames between successive lines (fractions: dense, motion blur)
    spacing_px: float    # px along the feature's path between successive lines; 0: by `interval`
    thickness_px: float  # stroke width
    opacity: float       # of the newest line
    decay: float         # fraction a line fades by over the streak's duration of age
    speed_threshold: float  # fraction of the edge's fastest speed below which it is not ghosted
    color: tuple[float, float, float]

    @classmethod
    def from_section(cls, s: Mapping) -> GhostStyle:
        return cls(enabled=bool(s["enabled"]), interval=float(s["interval"]), spacing_px=float(s["spacing_px"]),
                   thickness_px=float(s["thickness"]), opacity=float(s["opacity"]), decay=float(s["decay"]),
                   speed_threshold=float(s["speed_threshold"]), color=_rgb(s["color"]))


@dataclass(frozen=True)
class EchoStyle:
    """``echo``: faded copies of the whole feature's outline (Fig. 4 E, G)."""

    enabled: bool
    count: int
    interval: int        # frames between successive echoes
    spacing: float       # feature sizes (square root of its area) along its path between echoes; 0: by interval
    opacity: float       # of the nearest echo
    decay: float         # fraction the opacity fades by from nearest to furthest
    thickness_px: float  # stroke width of an outline
    color: tuple[float, float, float]

    @classmethod
    def from_section(cls, s: Mapping) -> EchoStyle:
        return cls(enabled=bool(s["enabled"]), count=int(s["count"]), interval=int(s["interval"]),
                   spacing=float(s["spacing"]),
                   opacity=float(s["opacity"]), decay=float(s["decay"]), thickness_px=float(s["thickness"]),
                   color=_rgb(s["color"]))


@dataclass(frozen=True)
class CueStyle:
    """The augmentation cues of one frame: streaks, ghosting lines, echoes."""

    streak: StreakStyle
    ghost: GhostStyle
    echo: EchoStyle

    @classmethod
    def from_style(cls, style: Mapping) -> CueStyle:
        """From a style resolved at one frame (``{"streak": {...}, "ghost": {...}, "echo": {...}}``)."""
        return cls(StreakStyle.from_section(style["streak"]), GhostStyle.from_section(style["ghost"]),
                   EchoStyle.from_section(style["echo"]))


@dataclass(frozen=True)
class SelectStyle:
    """``select``: the weights of Eq. (3) (:func:`mcflow.cues.hfilter.h_filter`)."""

    alpha: float         # per px/frame of mean speed
    beta: float          # per px of section length
    gamma: float         # per px of mean distance from the convex hull (a penalty)
    delta: float         # per px^2 of overlap with chosen streaks (a penalty)
    zeta: float          # per 1/px of mean boundary curvature
    w_px: float          # width the streaks are drawn with when measuring overlap
    lower_bound: float   # stop once the best gain falls below this

    @classmethod
    def from_section(cls, s: Mapping) -> SelectStyle:
        return cls(**{k: float(s[k]) for k in ("alpha", "beta", "gamma", "delta", "zeta", "lower_bound")},
                   w_px=float(s["w"]))

    def weights(self) -> dict[str, float]:
        """The keyword arguments of :func:`mcflow.cues.hfilter.h_filter`."""
        return {"alpha": self.alpha, "beta": self.beta, "gamma": self.gamma, "delta": self.delta,
                "zeta": self.zeta, "w": self.w_px, "lower_bound": self.lower_bound}


@dataclass(frozen=True)
class SmearStyle:
    """``smear``: the feature's own motion blur, its cell averaged along its recent path."""

    enabled: bool
    frames: float        # how far back the cell is averaged (the shutter)
    samples: int         # copies averaged over that time

    @classmethod
    def from_section(cls, s: Mapping) -> SmearStyle:
        return cls(enabled=bool(s["enabled"]), frames=float(s["frames"]), samples=int(s["samples"]))


@dataclass(frozen=True)
class DeformStyle:
    """``deform``: deformation cues (paper Sec. 4.2), drawn by the cell compositor on warp meshes."""

    mode: str            # none | squash | drag | inertia
    squash: float        # K of Eq. (6-7)
    v_min: float         # px/frame: no squash below
    v_max: float         # px/frame: full squash at and above
    extent: float        # s of Eq. (8), in multiples of the impact parameter D
    drag_mass_px: float  # F of Eq. (9)
    rigidity: float      # P of Eq. (9)

    @classmethod
    def from_section(cls, s: Mapping) -> DeformStyle:
        return cls(mode=str(s["mode"]), squash=float(s["squash"]), v_min=float(s["v_min"]),
                   v_max=float(s["v_max"]), extent=float(s["extent"]), drag_mass_px=float(s["drag_mass"]),
                   rigidity=float(s["rigidity"]))
