# expect: 20_not_a_mapping.yaml:1: a graph must be a YAML mapping
- mcflow: 1
