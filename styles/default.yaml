# default: a balanced base style. Streak lines with light ghosting, no echoes, no deformation.
# Other presets start from it with `base: default` and override a few params.
# Every param may also be a keyframe list, e.g.
#   width: [{frame: 0, value: 2}, {frame: 90, value: 8, ease: smooth}]
# Units: px = pixels of the output frame; frames = frame indices/counts; fractions are 0..1.
# Each numeric param has a range (mcflow/presets.py RANGES, listed in styles/README.md); values outside it are refused.

streak:                       # streak lines along selected smooth sections (paper Sec. 4.1)
  width: 6.0                  # px; diameter of the disc swept along the section, at the streak's head
  duration: 12                # frames; the paper's Delta: how far back in time the streak reaches
  color: [1.0, 1.0, 1.0]      # RGB, each 0..1
  opacity: 0.8                # 0..1; disc opacity at the head (0 hides streaks)
  size_decay: 0.7             # fraction 0..1 the disc diameter shrinks by over `duration` frames of age
  alpha_decay: 0.9            # fraction 0..1 the opacity fades by over `duration` frames of age
  spacing: 1.0                # px; distance between successive disc centres along the section
  secondary: 0                # count of sketchy secondary streaks drawn beside each streak
  jitter: 0.0                 # px; spatio-temporal offset amplitude of the secondary streaks
  fade_in: 3.0                # frames; a new streak's opacity rises from 0 over this many frames (0: at once)
  fade_out: 8.0               # frames; after its section ends a streak keeps its last curve and fades and shortens to nothing over this many frames (0: it vanishes at once)

ghost:                        # ghosting lines: copies of the trailing edge along the streak
  enabled: true               # true/false; draw ghosting lines at all
  interval: 6.0               # frames between successive ghosting lines (fractions allowed; <= 1 = dense, motion blur)
  spacing_px: 0.0             # px along the feature's path between successive ghosting lines, at any speed; 0: by `interval` instead
  thickness: 1.5              # px; stroke width of a ghosting line
  opacity: 0.5                # 0..1; opacity of the newest ghosting line
  decay: 0.8                  # fraction 0..1 a line's opacity fades by over streak.duration frames of age
  speed_threshold: 0.5        # fraction 0..1 of the edge's fastest speed; slower edge points are not ghosted
  color: [1.0, 1.0, 1.0]      # RGB, each 0..1

echo:                         # futurist echoes: faded copies of the whole feature (Fig. 4 E, G)
  enabled: false              # true/false; draw echoes at all
  count: 3                    # number of echoes behind the feature
  interval: 4                 # frames between successive echoes
  spacing: 0.0                # feature sizes (the square root of its area) along its path between echoes, at any speed and camera motion; 0: by `interval` instead
  opacity: 0.5                # 0..1; opacity of the nearest echo
  decay: 0.5                  # fraction 0..1 the opacity fades by from nearest to furthest echo
  thickness: 2.0              # px; stroke width of an echo's outline
  color: [1.0, 1.0, 1.0]      # RGB, each 0..1

select:                       # weights of Eq. (3), choosing which smooth sections get streaks
  alpha: 1.0                  # weight of mean speed v(x), per px/frame
  beta: 0.05                  # weight of section length L(x), per px
  gamma: 0.2                  # penalty weight of mean distance D(x) from the convex hull, per px
  delta: 0.05                 # penalty weight of overlap area omega with chosen streaks, per px^2
  zeta: 10.0                  # weight of mean boundary curvature rho(x), per 1/px
  w: 12.0                     # px; width the streaks are drawn with when measuring overlap omega (larger = sparser streaks)
  lower_bound: 1.0            # stop adding streaks once the gain of Eq. (3) falls below this

smear:                        # accumulated motion blur of the feature itself: its cell averaged along its recent path (cell compositor)
  enabled: false              # true/false; smear each feature's cell (with deform mode none)
  frames: 1.0                 # frames; how far back along its path the cell is averaged (the shutter)
  samples: 8                  # copies of the cell averaged over that time (more: smoother, slower)

deform:                       # deformation cues (paper Sec. 4.2)
  mode: none                  # none | squash | drag | inertia
  squash: 0.5                 # K of Eq. (6-7); k eases from 1 at v_min up to 1 + K at v_max
  v_min: 2.0                  # px/frame; below this centroid speed there is no squash
  v_max: 20.0                 # px/frame; at and above this speed the squash is full
  extent: 1.5                 # s of Eq. (8); collision influence reach, in multiples of the impact parameter D
  drag_mass: 8.0              # px; F of Eq. (9), the largest drag/inertia displacement (suggested mass)
  rigidity: 1.0               # P of Eq. (9), exponent > 0; larger = stiffer, only fast points bend
