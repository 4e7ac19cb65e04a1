# smear: true motion blur (Fig. 4 B, C, F, accumulated): each feature's cell averaged along the last frame of its path, as a long exposure would draw it; no lines. Needs the cell compositor (composite mode: cells).
base: default
streak:
  opacity: 0.0            # no streaks: the blur is the feature itself
ghost:
  enabled: false
smear:
  enabled: true
  frames: 1.0             # one frame of the path: a shutter open the whole frame
  samples: 12
