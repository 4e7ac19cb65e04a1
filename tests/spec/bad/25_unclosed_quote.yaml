# expect (explain): not valid YAML
mcflow: 1
description: "a clip
nodes:
  source: {op: solid}
