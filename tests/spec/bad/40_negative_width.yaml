# expect (explain): node 'source': param 'width' must be int in [1, 16384], got -5
mcflow: 1
nodes:
  source: {op: solid, params: {width: -5}}
