# expect: 13_bad_yaml.yaml:5: not valid YAML
mcflow: 1
nodes:
  source: {op: solid, params: {width: 3}
  other: {op: solid}
