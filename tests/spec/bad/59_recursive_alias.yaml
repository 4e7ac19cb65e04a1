# expect: 59_recursive_alias.yaml:5: alias '*loop' refers to a list or mapping that holds it
mcflow: 1
nodes:
  source: &loop
    op: *loop
