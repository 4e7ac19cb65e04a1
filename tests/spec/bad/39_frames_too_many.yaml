# expect: 39_frames_too_many.yaml:4: node 'source': param 'frames' must be int in [1, 100000], got 1000000000000
mcflow: 1
nodes:
  source: {op: synthetic, params: {frames: 1000000000000}}
