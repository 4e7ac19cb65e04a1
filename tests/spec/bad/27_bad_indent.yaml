# expect (explain): 27_bad_indent.yaml:6: not valid YAML
mcflow: 1
nodes:
  source:
    op: solid
   params: {width: 3}
