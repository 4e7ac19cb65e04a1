# expect: 19_bad_keyframes.yaml:4: style.streak.width: keyframe 2: frame 5 is not after frame 10
mcflow: 1
style:
  streak: {width: [{frame: 10, value: 2}, {frame: 5, value: 3}]}
nodes:
  source: {op: solid}
