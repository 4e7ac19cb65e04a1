# expect: 37_version_bool.yaml:2: unsupported graph version True
mcflow: yes
nodes:
  source: {op: solid}
