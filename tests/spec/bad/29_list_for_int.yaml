# expect (explain): node 'source': param 'width' must be int in [1, 16384], got [1, 2]
mcflow: 1
nodes:
  source: {op: solid, params: {width: [1, 2]}}
