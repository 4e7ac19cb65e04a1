# expect (explain): 72_duplicate_param.yaml:7: node 'source': 'width' is given twice (also on line 6); keep one
mcflow: 1
nodes:
  source:
    op: solid
    params: {width: 8,
             width: 9}
