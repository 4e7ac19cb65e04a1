# sketchy: each streak drawn with secondary streaks at small spatio-temporal offsets, for a
# hand-sketched or turbulent look (Sec. 4.1, "secondary streak lines").
base: default
streak:
  width: 3.0
  duration: 16
  opacity: 0.75
  secondary: 3
  jitter: 3.0
ghost:
  enabled: false
