# expect: 23_out_of_range.yaml:6: node 'render': param 'opacity' must be float in [0, 1], got 2 (keyframe at frame 9)
mcflow: 1
nodes:
  source: {op: synthetic}
  track: {op: synthetic_truth, inputs: {source: source}}
  render: {op: render, inputs: {frames: source, select: track, track: track, depth: track}, params: {opacity: [{frame: 0, value: 0.5}, {frame: 9, value: 2}]}}
