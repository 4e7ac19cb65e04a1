# expect: 33_inputs_not_mapping.yaml:6: node 'comp': `inputs:` must be a mapping
mcflow: 1
nodes:
  source: {op: solid}
  comp: {op: composite,
         inputs: [source, source]}
