# expect: 09_unknown_input.yaml:7: node 'comp': unknown input 'layr' for op 'composite' (did you mean 'layer'?)
mcflow: 1
nodes:
  source: {op: solid}
  comp:
    op: composite
    inputs: {frames: source, layr: source}
