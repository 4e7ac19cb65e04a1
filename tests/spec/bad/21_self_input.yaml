# expect: 21_self_input.yaml:4: node 'a': input 'frames' feeds the node into itself
mcflow: 1
nodes:
  a: {op: composite, inputs: {frames: a, layer: a}}
