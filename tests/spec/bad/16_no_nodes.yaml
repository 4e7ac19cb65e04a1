# expect: 16_no_nodes.yaml:3: `nodes:` must be a mapping
mcflow: 1
nodes: []
