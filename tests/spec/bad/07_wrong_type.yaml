# expect: 07_wrong_type.yaml:6: node 'source': param 'width' must be int in [1, 16384], got 'wide'
mcflow: 1
nodes:
  source:
    op: solid
    params: {width: wide}
