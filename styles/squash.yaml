# squash: squash-and-stretch deformation along the centroid trajectory (Sec. 4.2, Fig. 7).
base: streaks
deform:
  mode: squash
  squash: 0.6
  v_min: 3.0
  v_max: 25.0
  extent: 1.5
