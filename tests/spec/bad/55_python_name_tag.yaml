# expect: 55_python_name_tag.yaml:4: unsupported YAML tag '!!python/name:os.system'
mcflow: 1
nodes:
  source: !!python/name:os.system {op: solid}
