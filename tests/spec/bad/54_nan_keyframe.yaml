# expect (explain): style.ghost.opacity: keyframe 2: value nan is not a finite number
mcflow: 1
style:
  ghost:
    opacity: [{frame: 0, value: 0.5}, {frame: 9, value: .NaN}]
nodes:
  source: {op: solid}
