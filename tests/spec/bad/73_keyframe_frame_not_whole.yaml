# expect: style.streak.width: keyframe 2: frame must be an integer frame index, got 4.5
mcflow: 1
style:
  streak: {width: [{frame: 0, value: 2}, {frame: 4.5, value: 3}]}
nodes:
  source: {op: solid}
