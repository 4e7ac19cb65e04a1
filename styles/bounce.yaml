# bounce: squash and stretch with streak lines (Sec. 4.2, Fig. 7): the feature stretches along its
# arc in flight and squashes against the plane at each collision (Eq. 8; needs the collisions node).
base: streaks
deform:
  mode: squash
  squash: 0.5
  v_min: 3.0
  v_max: 30.0
  extent: 2.0
