# expect: 12_duplicate_node.yaml:5: 'source' is given twice (also on line 4); keep one
mcflow: 1
nodes:
  source: {op: solid}
  source: {op: solid, params: {width: 3}}
