# inertia: the feature's points run on as it slows and lag as it speeds up (Eq. 9 with each point's acceleration).
base: streaks
deform:
  mode: inertia
  drag_mass: 10.0
  rigidity: 1.5
