# expect: 61_collection_key.yaml:4: a mapping key must be a plain value
mcflow: 1
nodes:
  ? [source, other]
  : {op: solid}
