# expect: bad/01_no_version.yaml:1: missing the version key
nodes:
  source: {op: solid}
