# expect: 18_unknown_preset.yaml:3: no style preset named 'no_such_preset'
mcflow: 1
style: no_such_preset
nodes:
  source: {op: solid}
