# expect: node 'source': param 'fps' must be float in [0.1, 1000], got 0
mcflow: 1
nodes:
  source: {op: synthetic, params: {fps: 0}}
