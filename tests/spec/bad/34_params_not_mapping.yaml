# expect (explain): node 'source': `params:` must be a mapping
mcflow: 1
nodes:
  source: {op: solid, params: 3}
