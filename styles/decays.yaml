# decays: streaks and ghosting lines that fade independently (Fig. 4 A): long streaks that barely
# fade, with ghosting lines that die out quickly.
base: default
streak:
  width: 5.0
  duration: 20
  size_decay: 0.2
  alpha_decay: 0.3
ghost:
  enabled: true
  interval: 4
  thickness: 2.0
  opacity: 0.9
  decay: 1.0
  speed_threshold: 0.3
