# expect: param 'frames' must be int in [1, 100000], got True
mcflow: 1
nodes:
  source: {op: solid, params: {frames: yes}}
