# ghosts: streak lines plus sparse ghosting lines, traditional ghosting (Fig. 4 A, D).
base: default
streak:
  width: 4.0
  duration: 18
ghost:
  enabled: true
  interval: 5             # unused while spacing_px is set
  spacing_px: 12          # px along the path: as many lines for a fast ball as for a slow one
  thickness: 2.0
  opacity: 0.8
  decay: 0.6              # set apart from streak.alpha_decay: the decays are independent (Fig. 4 A)
  speed_threshold: 0.4
