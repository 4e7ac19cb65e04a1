# expect: 26_two_documents.yaml:5: the file holds more than one YAML document
mcflow: 1
nodes:
  source: {op: solid}
---
mcflow: 1
