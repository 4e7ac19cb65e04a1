# expect: 03_unknown_top_key.yaml:3: unknown top-level key 'node' (did you mean 'nodes'?)
mcflow: 1
node:
  source: {op: solid}
