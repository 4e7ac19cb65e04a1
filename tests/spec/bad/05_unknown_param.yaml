# expect: 05_unknown_param.yaml:4: node 'source': unknown param 'widht' for op 'solid' (did you mean 'width'?)
mcflow: 1
nodes:
  source: {op: solid, params: {widht: 10}}
