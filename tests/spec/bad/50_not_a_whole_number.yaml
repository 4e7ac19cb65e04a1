# expect (explain): param 'frames' must be int in [1, 100000], got 12.5; write a whole number
mcflow: 1
nodes:
  source: {op: solid, params: {frames: 12.5}}
