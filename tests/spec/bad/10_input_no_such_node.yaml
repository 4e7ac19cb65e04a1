# expect: 10_input_no_such_node.yaml:5: node 'comp': input 'layer' names node 'sorce', which does not exist (did you mean 'source'?)
mcflow: 1
nodes:
  source: {op: solid}
  comp: {op: composite, inputs: {frames: source, layer: sorce}}
