# expect (explain): unsupported YAML tag '!!python/object/apply:os.system'
mcflow: 1
description: !!python/object/apply:os.system ["touch pwned"]
nodes:
  source: {op: solid}
