# drag: the feature lags behind its motion as if dragged through a medium (Eq. 9).
base: streaks
deform:
  mode: drag
  drag_mass: 12.0
  rigidity: 2.0
