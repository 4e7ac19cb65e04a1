# expect: 57_custom_tag.yaml:3: unsupported YAML tag '!include'
mcflow: 1
style: !include mystyle.yaml
nodes:
  source: {op: solid}
