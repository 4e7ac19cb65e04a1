# expect: the graph has a cycle: a -> b -> a
mcflow: 1
nodes:
  a: {op: composite, inputs: {frames: b, layer: b}}
  b: {op: composite, inputs: {frames: a, layer: a}}
