# blur: faint ghosting lines sampled four times a frame, emulating motion blur (Fig. 4 B, C, F).
base: default
streak:
  opacity: 0.0            # no visible streaks: the blur is made of ghosting lines only
ghost:
  enabled: true
  interval: 0.25
  thickness: 3.0
  opacity: 0.3
  decay: 1.0
  speed_threshold: 0.2
