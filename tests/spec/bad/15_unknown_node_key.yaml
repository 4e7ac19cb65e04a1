# expect: 15_unknown_node_key.yaml:6: node 'source': unknown key 'param' (did you mean 'params'?)
mcflow: 1
nodes:
  source:
    op: solid
    param: {width: 3}
