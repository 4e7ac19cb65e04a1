# streaks-to-blur: interpolates through the parameter space over time (paper Sec. 5):
# crisp streak lines at frame 0 turn into dense motion-blur ghosting by frame 90.
base: default
streak:
  opacity: [{frame: 0, value: 0.85}, {frame: 90, value: 0.0, ease: smooth}]
  width: [{frame: 0, value: 6.0}, {frame: 90, value: 3.0, ease: smooth}]
ghost:
  enabled: true
  interval: [{frame: 0, value: 6}, {frame: 30, value: 3, ease: hold}, {frame: 60, value: 1, ease: hold}]
  thickness: 3.0
  opacity: [{frame: 0, value: 0.0}, {frame: 90, value: 0.25, ease: smooth}]
  decay: 1.0
