# expect: node 'render': param 'opacity' must be float in [0, 1], got 'high'
mcflow: 1
nodes:
  src: {op: solid}
  render: {op: render, inputs: {frames: src, select: src, track: src, depth: src}, params: {opacity: high}}
