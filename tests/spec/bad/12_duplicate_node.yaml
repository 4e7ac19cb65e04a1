# expect: 12_duplicate_node.yaml:5: duplicate key 'source'
mcflow: 1
nodes:
  source: {op: solid}
  source: {op: solid, params: {width: 3}}
