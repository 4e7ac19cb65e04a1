# expect: 47_keyframe_out_of_range.yaml:7: style.streak.width: keyframe 2: must be a number in [0, 256], got 300.0
mcflow: 1
style:
  streak:
    width:
      - {frame: 0, value: 4}
      - {frame: 30, value: 300}
nodes:
  source: {op: solid}
