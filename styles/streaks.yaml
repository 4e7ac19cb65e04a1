# streaks: streak lines only (no ghosting, echoes or deformation).
base: default
streak:
  width: 6.0
  duration: 15
  opacity: 0.85
ghost:
  enabled: false
echo:
  enabled: false
deform:
  mode: none
