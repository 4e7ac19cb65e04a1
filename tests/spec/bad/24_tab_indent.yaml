# expect: not valid YAML
mcflow: 1
nodes:
	source: {op: solid}
