# expect (explain): unsupported YAML tag '!!binary'
mcflow: 1
description: !!binary aGVsbG8=
nodes:
  source: {op: solid}
