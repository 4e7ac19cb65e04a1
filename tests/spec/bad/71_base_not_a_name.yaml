# expect: base: must name a preset or a .yaml file, got ['ghosts']
mcflow: 1
style: {base: [ghosts]}
nodes:
  source: {op: solid}
