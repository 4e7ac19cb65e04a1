# expect: 08_missing_input.yaml:5: node 'comp': missing input 'layer' for op 'composite'
mcflow: 1
nodes:
  source: {op: solid}
  comp: {op: composite, inputs: {frames: source}}
