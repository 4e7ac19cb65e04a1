# blur: motion blur as dense ghosting (Fig. 4 B, C, F): faint trailing-edge lines at most 1.5 px
# apart along the path at any speed, so a fast feature reads as a smear, not a comb.
base: default
streak:
  opacity: 0.0            # no visible streaks: the blur is made of ghosting lines only
ghost:
  enabled: true
  interval: 0.25          # unused while spacing_px is set (it bounds the budget check)
  spacing_px: 1.5         # px along the path between lines: dense at any speed
  thickness: 3.0
  opacity: 0.18           # each line faint: about two overlap at every pixel of the smear
  decay: 1.0
  speed_threshold: 0.2
