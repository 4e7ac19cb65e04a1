# expect: param 'frames' must be int in [1, 100000], got 99999999999999999999999999999999
mcflow: 1
nodes:
  source: {op: solid, params: {frames: 99999999999999999999999999999999}}
