# expect: node 'comp': input 'frames' must name another node
mcflow: 1
nodes:
  source: {op: solid}
  comp: {op: composite, inputs: {frames: 3, layer: source}}
