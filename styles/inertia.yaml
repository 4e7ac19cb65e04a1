# inertia: points overshoot in the direction of acceleration (Eq. 9 with acceleration, added).
base: streaks
deform:
  mode: inertia
  drag_mass: 10.0
  rigidity: 1.5
