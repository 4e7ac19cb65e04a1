# expect: 04_unknown_op.yaml:4: node 'source': unknown op 'sold' (did you mean 'solid'?)
mcflow: 1
nodes:
  source: {op: sold}
