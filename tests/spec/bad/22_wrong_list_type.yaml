# expect: 22_wrong_list_type.yaml:4: node 'source': param 'color' must be list[int in [0, 255]], got ['red']
mcflow: 1
nodes:
  source: {op: solid, params: {color: [red]}}
