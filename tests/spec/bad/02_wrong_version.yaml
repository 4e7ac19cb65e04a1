# expect: 02_wrong_version.yaml:2: unsupported graph version 2
mcflow: 2
nodes:
  source: {op: solid}
