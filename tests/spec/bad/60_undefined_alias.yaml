# expect (explain): alias '*defaults' has no anchor '&defaults' before it
mcflow: 1
nodes:
  source: {op: solid, params: *defaults}
