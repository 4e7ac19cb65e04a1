# expect: 14_node_not_mapping.yaml:4: node 'source': a node must be a mapping
mcflow: 1
nodes:
  source: solid
